// faultfs: an LD_PRELOAD library that makes writing under one directory fail while a control file
// exists, so tests can take a real server's output away and give it back mid-run.
//
//   FAULTFS_DIR=/abs/dir      the directory whose files (and subdirectories) fail
//   FAULTFS_EXCEPT=/abs/sub   (optional) a directory under it that stays writable
//   FAULTFS_CONTROL=/abs/file faults are on while this file exists (checked at every call)
//   FAULTFS_ERRNO=ENOSPC      (default) a full disk: files can still be opened, but write(2) on them
//                             fails, as do mkdir(2) and fopen(3) for writing (stdio's writes cannot be
//                             interposed one by one)
//   FAULTFS_ERRNO=EACCES      an unwritable directory: opening for writing, creating, mkdir and
//                             rename under it fail (unlink is left alone: a writer's clean-up of its
//                             temporary is still seen to work)
//
// Paths are made absolute against the working directory (or openat's directory) before they are
// compared, so relative paths count too; ".." is not resolved (tests name the directory plainly).
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

static const char* env_or_null(const char* name) {
  const char* v = getenv(name);
  return v && *v ? v : NULL;
}

static int fault_errno(void) {
  const char* e = env_or_null("FAULTFS_ERRNO");
  return e && strcmp(e, "EACCES") == 0 ? EACCES : ENOSPC;
}

static int faults_on(void) {
  const char* control = env_or_null("FAULTFS_CONTROL");
  if (!control || !env_or_null("FAULTFS_DIR")) return 0;
  const int saved = errno;
  struct stat st;
  const int on = stat(control, &st) == 0;
  errno = saved;
  return on;
}

// dirfd's path (or the working directory) joined with a relative path.
static int absolute(int dirfd, const char* path, char* out, size_t size) {
  if (!path) return 0;
  if (path[0] == '/') return snprintf(out, size, "%s", path) < (int)size;
  char base[PATH_MAX];
  if (dirfd == AT_FDCWD) {
    if (!getcwd(base, sizeof base)) return 0;
  } else {
    char link[64];
    snprintf(link, sizeof link, "/proc/self/fd/%d", dirfd);
    const ssize_t n = readlink(link, base, sizeof base - 1);
    if (n < 0) return 0;
    base[n] = '\0';
  }
  return snprintf(out, size, "%s/%s", base, path) < (int)size;
}

static int is_under(const char* abs, const char* dir) {
  size_t n = strlen(dir);
  while (n > 1 && dir[n - 1] == '/') --n;
  return strncmp(abs, dir, n) == 0 && (abs[n] == '\0' || abs[n] == '/');
}

static int under_dir(const char* abs) {
  const char* except = env_or_null("FAULTFS_EXCEPT");
  return is_under(abs, env_or_null("FAULTFS_DIR")) && !(except && is_under(abs, except));
}

static int path_faults(int dirfd, const char* path) {
  if (!faults_on()) return 0;
  char abs[PATH_MAX];
  return absolute(dirfd, path, abs, sizeof abs) && under_dir(abs);
}

static int fd_faults(int fd) {
  if (!faults_on()) return 0;
  char link[64], target[PATH_MAX];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const int saved = errno;
  const ssize_t n = readlink(link, target, sizeof target - 1);
  errno = saved;
  if (n <= 0 || target[0] != '/') return 0;  // sockets, pipes, eventfds
  target[n] = '\0';
  return under_dir(target);
}

#define REAL(ret, name, ...)              \
  static ret (*real_##name)(__VA_ARGS__); \
  if (!real_##name) real_##name = (ret(*)(__VA_ARGS__))dlsym(RTLD_NEXT, #name)

static int opens_for_writing(int flags) {
  return (flags & (O_WRONLY | O_RDWR | O_CREAT | O_TRUNC)) != 0;
}

static int open_fails(int dirfd, const char* path, int flags) {
  // ENOSPC: creating a file needs no data block, writing it does: open succeeds, write fails.
  return fault_errno() == EACCES && opens_for_writing(flags) && path_faults(dirfd, path);
}

int open(const char* path, int flags, ...) {
  REAL(int, open, const char*, int, ...);
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  if (open_fails(AT_FDCWD, path, flags)) return errno = EACCES, -1;
  return real_open(path, flags, mode);
}

int open64(const char* path, int flags, ...) {
  REAL(int, open64, const char*, int, ...);
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  if (open_fails(AT_FDCWD, path, flags)) return errno = EACCES, -1;
  return real_open64(path, flags, mode);
}

int openat(int dirfd, const char* path, int flags, ...) {
  REAL(int, openat, int, const char*, int, ...);
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  if (open_fails(dirfd, path, flags)) return errno = EACCES, -1;
  return real_openat(dirfd, path, flags, mode);
}

int openat64(int dirfd, const char* path, int flags, ...) {
  REAL(int, openat64, int, const char*, int, ...);
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  if (open_fails(dirfd, path, flags)) return errno = EACCES, -1;
  return real_openat64(dirfd, path, flags, mode);
}

int creat(const char* path, mode_t mode) {
  REAL(int, creat, const char*, mode_t);
  if (open_fails(AT_FDCWD, path, O_CREAT | O_WRONLY)) return errno = EACCES, -1;
  return real_creat(path, mode);
}

static int fopen_fails(const char* path, const char* mode) {
  // stdio writes through glibc's internal write, which cannot be interposed: fail at the open.
  return mode && (strchr(mode, 'w') || strchr(mode, 'a') || strchr(mode, '+')) && path_faults(AT_FDCWD, path);
}

FILE* fopen(const char* path, const char* mode) {
  REAL(FILE*, fopen, const char*, const char*);
  if (fopen_fails(path, mode)) return errno = fault_errno(), (FILE*)NULL;
  return real_fopen(path, mode);
}

FILE* fopen64(const char* path, const char* mode) {
  REAL(FILE*, fopen64, const char*, const char*);
  if (fopen_fails(path, mode)) return errno = fault_errno(), (FILE*)NULL;
  return real_fopen64(path, mode);
}

ssize_t write(int fd, const void* buf, size_t n) {
  REAL(ssize_t, write, int, const void*, size_t);
  if (n > 0 && fd_faults(fd)) return errno = fault_errno(), -1;
  return real_write(fd, buf, n);
}

ssize_t pwrite(int fd, const void* buf, size_t n, off_t off) {
  REAL(ssize_t, pwrite, int, const void*, size_t, off_t);
  if (n > 0 && fd_faults(fd)) return errno = fault_errno(), -1;
  return real_pwrite(fd, buf, n, off);
}

ssize_t pwrite64(int fd, const void* buf, size_t n, off_t off) {
  REAL(ssize_t, pwrite64, int, const void*, size_t, off_t);
  if (n > 0 && fd_faults(fd)) return errno = fault_errno(), -1;
  return real_pwrite64(fd, buf, n, off);
}

int mkdir(const char* path, mode_t mode) {
  REAL(int, mkdir, const char*, mode_t);
  if (path_faults(AT_FDCWD, path)) {
    // An existing directory stays EEXIST (create_directories relies on it).
    struct stat st;
    if (stat(path, &st) == 0) return errno = EEXIST, -1;
    return errno = fault_errno(), -1;
  }
  return real_mkdir(path, mode);
}

static int eacces_on(int dirfd, const char* path) {
  return fault_errno() == EACCES && path_faults(dirfd, path);
}

int rename(const char* from, const char* to) {
  REAL(int, rename, const char*, const char*);
  if (eacces_on(AT_FDCWD, from) || eacces_on(AT_FDCWD, to)) return errno = EACCES, -1;
  return real_rename(from, to);
}

int renameat(int fromfd, const char* from, int tofd, const char* to) {
  REAL(int, renameat, int, const char*, int, const char*);
  if (eacces_on(fromfd, from) || eacces_on(tofd, to)) return errno = EACCES, -1;
  return real_renameat(fromfd, from, tofd, to);
}
