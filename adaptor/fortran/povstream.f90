! povstream adaptor for Fortran solvers: module povstream over the C API (povstream/adaptor.h), with
! iso_c_binding only (no MPI module is needed to build it; the communicator is a Fortran handle). Fortran
! 2018 (is_contiguous): gfortran 9 or later.
!
!   use mpi
!   use povstream
!   type(povstream_adaptor) :: vis
!   type(povstream_patch) :: patch
!   real(c_double), allocatable, target :: rho(:, :, :)       ! rho(x, y, z): x fastest, one ghost layer
!   character(len=512) :: err
!   allocate (rho(0:nx + 1, 0:ny + 1, 0:nz + 1))
!   if (povstream_open(vis, 'run.prm', MPI_COMM_WORLD, [gx, gy, gz], err) /= POVSTREAM_OK) print *, trim(err)
!   do step = 0, steps - 1
!     call solve(step)
!     if (povstream_begin_frame(vis, step) == 1) then         ! this step is written (per `spacing`)
!       ierr = povstream_patch_contiguous(patch, lo, hi, 1, rho)
!       ierr = povstream_put_field(vis, 'FIELD_DENS', patch)
!       ierr = povstream_end_frame(vis)
!     end if
!   end do
!   call povstream_close(vis)
!
! Layout: Fortran arrays are column-major, so an array declared (x, y, z) has x fastest, which is the
! C API's contiguous layout; povstream_patch_contiguous describes such an array as it is. An array declared
! (z, y, x), or any other layout, is described by setting the patch's strides (in elements) by hand. Vector
! fields are rank 4: (3, x, y, z) is interleaved (component fastest), (x, y, z, 3) is planar.
!
! The functions return the C API's statuses and mean what its comments in adaptor.h say: every put and
! end_frame return POVSTREAM_OK (the data was taken), POVSTREAM_DROPPED (the frame is dropped, the queue was
! full: nothing of it is taken) or POVSTREAM_ERROR (misuse; povstream_last_error says why); begin_frame 1
! or 0. No call stops the program.
module povstream
  use, intrinsic :: iso_c_binding
  implicit none
  private

  integer(c_int), parameter, public :: POVSTREAM_OK = 0, POVSTREAM_ERROR = -1, POVSTREAM_DROPPED = -2
  integer(c_int), parameter, public :: POVSTREAM_FLOAT32 = 1, POVSTREAM_FLOAT64 = 2, POVSTREAM_UINT8 = 3, &
                                       POVSTREAM_UINT16 = 4, POVSTREAM_UINT32 = 5
  integer(c_int), parameter, public :: POVSTREAM_FULL_MASK_EVERY = 32
  integer(c_int), parameter, public :: POVSTREAM_SPHERE = 1, POVSTREAM_BOX = 2, POVSTREAM_CAPSULE = 3, &
                                       POVSTREAM_CYLINDER = 4, POVSTREAM_PLANE = 5

  ! struct povstream_patch: a local block of a field (lo/hi global 1-based cells of the interior).
  type, bind(C), public :: povstream_patch
    integer(c_int) :: lo(3) = 0, hi(3) = 0
    integer(c_int) :: ghost = 0
    type(c_ptr) :: data = c_null_ptr
    integer(c_int) :: type = 0         ! POVSTREAM_FLOAT32 ...
    integer(c_int) :: components = 0
    integer(c_int64_t) :: stride_x = 0, stride_y = 0, stride_z = 0, stride_c = 0
  end type povstream_patch

  ! struct povstream_frame_stats. The C counters are unsigned; they fit in integer(c_int64_t).
  ! objects_rejected, server_alive, reconnects and redirects are the members appended at the end of the C struct
  ! over time; with a C adaptor that does not have them yet they keep their defaults (this type is then
  ! longer than the C struct, which is safe: C writes only its own members).
  type, bind(C), public :: povstream_frame_stats
    integer(c_int64_t) :: frame = 0
    integer(c_int) :: dropped = 0
    integer(c_int64_t) :: frames_produced = 0, frames_sent = 0, frames_dropped = 0
    integer(c_int64_t) :: bytes_sent = 0, bytes_in_flight = 0
    real(c_double) :: seconds = 0
    integer(c_int64_t) :: frames_delivered = 0
    integer(c_int64_t) :: objects_rejected = 0
    integer(c_int) :: server_alive = 1        ! 1 while the server answers, 0 once it is gone
    integer(c_int64_t) :: reconnects = 0      ! times this rank said Hello again
    integer(c_int64_t) :: redirects = 0       ! times it followed a server's redirect to another process
  end type povstream_frame_stats

  ! struct povstream_object: one rigid object's state (see povstream_put_objects in adaptor.h).
  ! id is C's uint64_t: its 64 bits are the id. Fortran has no unsigned integer, so an id of 2**63 or more
  ! is a negative integer(c_int64_t) here: id = -1 is the id 2**64 - 1 (object18446744073709551615_position
  ! in the scene), id = -huge(id) - 1 is 2**63. Set it from the unsigned value's bit pattern (for instance
  ! with transfer or ibset/ior on a UID's rank bits), not by converting the number.
  type, bind(C), public :: povstream_object
    integer(c_int64_t) :: id = 0              ! any bit pattern: the unsigned id (see above)
    integer(c_int) :: shape = 0               ! POVSTREAM_SPHERE ...
    integer(c_int) :: vis_type = 0
    real(c_double) :: size(3) = 0
    real(c_double) :: position(3) = 0
    real(c_double) :: rotation(4) = [1, 0, 0, 0]  ! unit quaternion w, x, y, z
    real(c_double) :: velocity(3) = 0
    real(c_double) :: angular_velocity(3) = 0
    real(c_double) :: force(3) = 0
  end type povstream_object

  ! The adaptor handle. ptr is the C povstream_adaptor*, for the C calls bound below as they are.
  type, public :: povstream_adaptor
    type(c_ptr) :: ptr = c_null_ptr
  end type povstream_adaptor

  public :: povstream_open, povstream_needs_field, povstream_begin_frame, povstream_put_field, &
            povstream_put_flags, povstream_end_frame, povstream_close, povstream_last_error, &
            povstream_patch_contiguous
  public :: povstream_put_objects, povstream_put_fill_levels, povstream_name_flag

  ! Fills a povstream_patch for a whole contiguous array (declare it `target`): rank 3 for scalars and
  ! flags (x, y, z), rank 4 for vectors with interleaved = .true. for (3, x, y, z), .false. for
  ! (x, y, z, 3). The value type follows the array's type: real(c_float), real(c_double), and for flags
  ! integer(c_int8_t), (c_int16_t), (c_int32_t), read as unsigned bit patterns. Returns POVSTREAM_OK, or
  ! POVSTREAM_ERROR (reason in errmsg) if the array is not the block lo..hi with `ghost` layers around it
  ! or is not contiguous; the patch's data is then null, so a put with it fails too.
  interface povstream_patch_contiguous
    module procedure patch_f32, patch_f64, patch_f32_vector, patch_f64_vector, patch_u8, patch_u16, patch_u32
  end interface povstream_patch_contiguous

  ! begin_frame takes the step as integer(c_int) or integer(c_int64_t).
  interface povstream_begin_frame
    module procedure begin_frame_i32, begin_frame_i64
  end interface povstream_begin_frame

  ! Names a flag of the solver's flag field (povstream_name_flag in adaptor.h): in flag_field the flag called
  ! name is bits (nonzero; usually one bit), e.g. povstream_name_flag(vis, 'FLAG_FIELD', 'NoSlip', 2) for
  ! waLBerla's second registered flag. bits is integer(c_int32_t) (default integer, read as an unsigned bit
  ! pattern: -2147483648 is the bit 2147483648) or integer(c_int64_t). Call it after open, before that flag
  ! field's first put_flags. Returns POVSTREAM_OK or POVSTREAM_ERROR (povstream_last_error says why).
  interface povstream_name_flag
    module procedure name_flag_i32, name_flag_i64
  end interface povstream_name_flag

  ! The C calls of the object states and the free-surface fill levels, bound as they are: pass vis%ptr.
  interface
    integer(c_int) function povstream_put_objects(a, objects, count) bind(C, name='povstream_put_objects')
      import :: c_int, c_ptr, c_size_t, povstream_object
      type(c_ptr), value :: a
      type(povstream_object), intent(in) :: objects(*)
      integer(c_size_t), value :: count
    end function povstream_put_objects
    ! normals: omit it when the solver has none (C receives NULL).
    integer(c_int) function povstream_put_fill_levels(a, fill, normals) bind(C, name='povstream_put_fill_levels')
      import :: c_int, c_ptr, povstream_patch
      type(c_ptr), value :: a
      type(povstream_patch), intent(in) :: fill
      type(povstream_patch), intent(in), optional :: normals
    end function povstream_put_fill_levels
  end interface

  ! The rest of the C API, wrapped by the module procedures below.
  interface
    type(c_ptr) function c_open_f(parameter_file, comm, domain, endpoint, err, err_len) &
      bind(C, name='povstream_open_f')
      import :: c_ptr, c_char, c_int, c_size_t
      character(kind=c_char), intent(in) :: parameter_file(*), endpoint(*)
      integer(c_int), value :: comm
      integer(c_int), intent(in) :: domain(3)
      character(kind=c_char), intent(out) :: err(*)
      integer(c_size_t), value :: err_len
    end function c_open_f
    type(c_ptr) function c_open_dx_f(parameter_file, comm, domain, dx, endpoint, err, err_len) &
      bind(C, name='povstream_open_dx_f')
      import :: c_ptr, c_char, c_int, c_size_t, c_double
      character(kind=c_char), intent(in) :: parameter_file(*), endpoint(*)
      integer(c_int), value :: comm
      integer(c_int), intent(in) :: domain(3)
      real(c_double), value :: dx
      character(kind=c_char), intent(out) :: err(*)
      integer(c_size_t), value :: err_len
    end function c_open_dx_f
    integer(c_int) function c_needs_field(a, field) bind(C, name='povstream_needs_field')
      import :: c_int, c_ptr, c_char
      type(c_ptr), value :: a
      character(kind=c_char), intent(in) :: field(*)
    end function c_needs_field
    integer(c_int) function c_begin_frame(a, step) bind(C, name='povstream_begin_frame')
      import :: c_int, c_ptr, c_int64_t
      type(c_ptr), value :: a
      integer(c_int64_t), value :: step
    end function c_begin_frame
    integer(c_int) function c_put_field(a, field, patch) bind(C, name='povstream_put_field')
      import :: c_int, c_ptr, c_char, povstream_patch
      type(c_ptr), value :: a
      character(kind=c_char), intent(in) :: field(*)
      type(povstream_patch), intent(in) :: patch
    end function c_put_field
    integer(c_int) function c_name_flag(a, flag_field, name, bits) bind(C, name='povstream_name_flag')
      import :: c_int, c_ptr, c_char, c_int64_t
      type(c_ptr), value :: a
      character(kind=c_char), intent(in) :: flag_field(*), name(*)
      integer(c_int64_t), value :: bits  ! uint64_t in C: the same bits
    end function c_name_flag
    integer(c_int) function c_put_flags(a, field, patch) bind(C, name='povstream_put_flags')
      import :: c_int, c_ptr, c_char, povstream_patch
      type(c_ptr), value :: a
      character(kind=c_char), intent(in) :: field(*)
      type(povstream_patch), intent(in) :: patch
    end function c_put_flags
    integer(c_int) function c_end_frame(a, stats) bind(C, name='povstream_end_frame')
      import :: c_int, c_ptr
      type(c_ptr), value :: a, stats
    end function c_end_frame
    subroutine c_close_stats(a, stats) bind(C, name='povstream_close_stats')
      import :: c_ptr
      type(c_ptr), value :: a, stats
    end subroutine c_close_stats
    type(c_ptr) function c_last_error(a) bind(C, name='povstream_last_error')
      import :: c_ptr
      type(c_ptr), value :: a
    end function c_last_error
    subroutine c_patch_contiguous(patch, lo, hi, ghost, data, type, components, interleaved) &
      bind(C, name='povstream_patch_contiguous')
      import :: c_int, c_ptr, povstream_patch
      type(povstream_patch), intent(out) :: patch
      integer(c_int), intent(in) :: lo(3), hi(3)
      integer(c_int), value :: ghost, type, components, interleaved
      type(c_ptr), value :: data
    end subroutine c_patch_contiguous
    integer(c_size_t) function c_strlen(s) bind(C, name='strlen')
      import :: c_size_t, c_ptr
      type(c_ptr), value :: s
    end function c_strlen
  end interface

contains

  ! Opens the adaptor on every rank of the Fortran communicator `comm` (collective; with `use mpi_f08`
  ! pass comm%MPI_VAL). domain: interior cells in x, y, z. endpoint: the server, e.g.
  ! 'tcp://127.0.0.1:5555' (or 'tcp:127.0.0.1:5555'); absent or '' -> $POVSTREAM_ENDPOINT -> the
  ! povray block's `server` key.
  ! dx: the solver's cell size (physical units; values without `L` are divided by it); absent -> the
  ! parameter file's `dx` (the solver's block, as `povstream check` reads it), else 1. Given while the
  ! file has another dx: open fails, naming both (povstream_open_dx in adaptor.h).
  ! Returns POVSTREAM_OK, or POVSTREAM_ERROR with the reason in errmsg (vis is then not open).
  integer function povstream_open(vis, parameter_file, comm, domain, errmsg, endpoint, dx) result(status)
    type(povstream_adaptor), intent(out) :: vis
    character(len=*), intent(in) :: parameter_file
    integer, intent(in) :: comm
    integer, intent(in) :: domain(3)
    character(len=*), intent(out), optional :: errmsg
    character(len=*), intent(in), optional :: endpoint
    real(c_double), intent(in), optional :: dx
    character(kind=c_char) :: err(1024)
    character(len=:), allocatable :: ep

    ep = ''
    if (present(endpoint)) ep = trim(endpoint)
    err(1) = c_null_char
    if (present(dx)) then
      vis%ptr = c_open_dx_f(c_string(parameter_file), int(comm, c_int), int(domain, c_int), dx, &
                            ep//c_null_char, err, size(err, kind=c_size_t))
    else
      vis%ptr = c_open_f(c_string(parameter_file), int(comm, c_int), int(domain, c_int), ep//c_null_char, &
                         err, size(err, kind=c_size_t))
    end if
    if (c_associated(vis%ptr)) then
      status = POVSTREAM_OK
      if (present(errmsg)) errmsg = ''
    else
      status = POVSTREAM_ERROR
      if (present(errmsg)) errmsg = from_c_chars(err)
    end if
  end function povstream_open

  ! .true. if the scene needs this field (a solver may skip computing the others).
  logical function povstream_needs_field(vis, field)
    type(povstream_adaptor), intent(in) :: vis
    character(len=*), intent(in) :: field
    povstream_needs_field = c_needs_field(vis%ptr, c_string(field)) == 1
  end function povstream_needs_field

  integer function begin_frame_i32(vis, step) result(status)
    type(povstream_adaptor), intent(in) :: vis
    integer(c_int32_t), intent(in) :: step
    status = c_begin_frame(vis%ptr, int(step, c_int64_t))
  end function begin_frame_i32

  integer function begin_frame_i64(vis, step) result(status)
    type(povstream_adaptor), intent(in) :: vis
    integer(c_int64_t), intent(in) :: step
    status = c_begin_frame(vis%ptr, step)
  end function begin_frame_i64

  integer function povstream_put_field(vis, field, patch) result(status)
    type(povstream_adaptor), intent(in) :: vis
    character(len=*), intent(in) :: field
    type(povstream_patch), intent(in) :: patch
    status = c_put_field(vis%ptr, c_string(field), patch)
  end function povstream_put_field

  integer function povstream_put_flags(vis, field, patch) result(status)
    type(povstream_adaptor), intent(in) :: vis
    character(len=*), intent(in) :: field
    type(povstream_patch), intent(in) :: patch
    status = c_put_flags(vis%ptr, c_string(field), patch)
  end function povstream_put_flags

  integer function name_flag_i32(vis, flag_field, name, bits) result(status)
    type(povstream_adaptor), intent(in) :: vis
    character(len=*), intent(in) :: flag_field, name
    integer(c_int32_t), intent(in) :: bits
    ! The 32 bits as they are: a negative value is a flag with bit 32 set, not 64 bits of sign.
    status = c_name_flag(vis%ptr, c_string(flag_field), c_string(name), &
                         iand(int(bits, c_int64_t), int(z'FFFFFFFF', c_int64_t)))
  end function name_flag_i32

  integer function name_flag_i64(vis, flag_field, name, bits) result(status)
    type(povstream_adaptor), intent(in) :: vis
    character(len=*), intent(in) :: flag_field, name
    integer(c_int64_t), intent(in) :: bits
    status = c_name_flag(vis%ptr, c_string(flag_field), c_string(name), bits)
  end function name_flag_i64

  integer function povstream_end_frame(vis, stats) result(status)
    type(povstream_adaptor), intent(in) :: vis
    type(povstream_frame_stats), intent(out), optional, target :: stats
    if (present(stats)) then
      status = c_end_frame(vis%ptr, c_loc(stats))
    else
      status = c_end_frame(vis%ptr, c_null_ptr)
    end if
  end function povstream_end_frame

  ! Flushes, says goodbye, waits for the server's answer (bounded by `close_timeout`; a server that had
  ! answered and dropped the connection is waited for, and hears this rank's Hello and Bye again) and frees; with
  ! stats, this rank's final counts are written first. vis is not open afterwards (closing it again is a
  ! no-op).
  subroutine povstream_close(vis, stats)
    type(povstream_adaptor), intent(inout) :: vis
    type(povstream_frame_stats), intent(out), optional, target :: stats
    if (present(stats)) then
      call c_close_stats(vis%ptr, c_loc(stats))
    else
      call c_close_stats(vis%ptr, c_null_ptr)
    end if
    vis%ptr = c_null_ptr
  end subroutine povstream_close

  ! The reason of the last POVSTREAM_ERROR on this handle ('no adaptor' if it is not open).
  function povstream_last_error(vis) result(msg)
    type(povstream_adaptor), intent(in) :: vis
    character(len=:), allocatable :: msg
    type(c_ptr) :: p
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    p = c_last_error(vis%ptr)
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate (character(len=n) :: msg)
    do i = 1, n
      msg(i:i) = chars(i)
    end do
  end function povstream_last_error

  integer function patch_f32(patch, lo, hi, ghost, data, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    real(c_float), intent(in), target :: data(:, :, :)
    character(len=*), intent(out), optional :: errmsg
    status = fill_patch(patch, lo, hi, ghost, shape(data), is_contiguous(data), first(), &
                        POVSTREAM_FLOAT32, 1, 0, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3)))
    end function first
  end function patch_f32

  integer function patch_f64(patch, lo, hi, ghost, data, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    real(c_double), intent(in), target :: data(:, :, :)
    character(len=*), intent(out), optional :: errmsg
    status = fill_patch(patch, lo, hi, ghost, shape(data), is_contiguous(data), first(), &
                        POVSTREAM_FLOAT64, 1, 0, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3)))
    end function first
  end function patch_f64

  integer function patch_f32_vector(patch, lo, hi, ghost, data, interleaved, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    real(c_float), intent(in), target :: data(:, :, :, :)
    logical, intent(in) :: interleaved
    character(len=*), intent(out), optional :: errmsg
    status = fill_vector(patch, lo, hi, ghost, shape(data), interleaved, is_contiguous(data), first(), &
                         POVSTREAM_FLOAT32, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) &
        first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3), lbound(data, 4)))
    end function first
  end function patch_f32_vector

  integer function patch_f64_vector(patch, lo, hi, ghost, data, interleaved, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    real(c_double), intent(in), target :: data(:, :, :, :)
    logical, intent(in) :: interleaved
    character(len=*), intent(out), optional :: errmsg
    status = fill_vector(patch, lo, hi, ghost, shape(data), interleaved, is_contiguous(data), first(), &
                         POVSTREAM_FLOAT64, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) &
        first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3), lbound(data, 4)))
    end function first
  end function patch_f64_vector

  integer function patch_u8(patch, lo, hi, ghost, data, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    integer(c_int8_t), intent(in), target :: data(:, :, :)
    character(len=*), intent(out), optional :: errmsg
    status = fill_patch(patch, lo, hi, ghost, shape(data), is_contiguous(data), first(), &
                        POVSTREAM_UINT8, 1, 0, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3)))
    end function first
  end function patch_u8

  integer function patch_u16(patch, lo, hi, ghost, data, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    integer(c_int16_t), intent(in), target :: data(:, :, :)
    character(len=*), intent(out), optional :: errmsg
    status = fill_patch(patch, lo, hi, ghost, shape(data), is_contiguous(data), first(), &
                        POVSTREAM_UINT16, 1, 0, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3)))
    end function first
  end function patch_u16

  integer function patch_u32(patch, lo, hi, ghost, data, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost
    integer(c_int32_t), intent(in), target :: data(:, :, :)
    character(len=*), intent(out), optional :: errmsg
    status = fill_patch(patch, lo, hi, ghost, shape(data), is_contiguous(data), first(), &
                        POVSTREAM_UINT32, 1, 0, errmsg)
  contains
    type(c_ptr) function first()
      first = c_null_ptr
      if (size(data) > 0) first = c_loc(data(lbound(data, 1), lbound(data, 2), lbound(data, 3)))
    end function first
  end function patch_u32

  ! A rank-4 array: the component dimension is the first (interleaved) or the last (planar) one.
  integer function fill_vector(patch, lo, hi, ghost, extents, interleaved, contiguous, address, type, errmsg) &
    result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost, extents(4), type
    logical, intent(in) :: interleaved, contiguous
    type(c_ptr), intent(in) :: address
    character(len=*), intent(out), optional :: errmsg
    if (interleaved) then
      status = fill_patch(patch, lo, hi, ghost, extents(2:4), contiguous, address, type, &
                          extents(1), 1, errmsg)
    else
      status = fill_patch(patch, lo, hi, ghost, extents(1:3), contiguous, address, type, &
                          extents(4), 0, errmsg)
    end if
  end function fill_vector

  ! cells: the array's extents in x, y, z; address: its first element.
  integer function fill_patch(patch, lo, hi, ghost, cells, contiguous, address, type, ncomp, &
                              interleaved, errmsg) result(status)
    type(povstream_patch), intent(out) :: patch
    integer, intent(in) :: lo(3), hi(3), ghost, cells(3), type, ncomp, interleaved
    logical, intent(in) :: contiguous
    type(c_ptr), intent(in) :: address
    character(len=*), intent(out), optional :: errmsg
    character(len=512) :: why
    integer :: need(3)

    why = ''
    need = hi - lo + 1 + 2*ghost
    if (ghost < 0) then
      write (why, '(a, i0)') 'negative ghost layers: ', ghost
    else if (any(cells /= need)) then
      write (why, '(a, 3(i0, :, " x "), a, 3(i0, :, ", "), a, 3(i0, :, ", "), a, i0, a, 3(i0, :, " x "), a)') &
        'the array is ', cells, ' cells in x, y, z but the block <', lo, '> to <', hi, '> with ', ghost, &
        ' ghost layers needs ', need, ' (declare it (x, y, z): x fastest)'
    else if (.not. contiguous) then
      why = 'the array is not contiguous (an array section?): pass a whole array, or set the strides by hand'
    else if (.not. c_associated(address)) then
      why = 'the array is empty'
    end if
    if (len_trim(why) > 0) then
      patch%data = c_null_ptr
      status = POVSTREAM_ERROR
      if (present(errmsg)) errmsg = '[povstream adaptor] povstream_patch_contiguous: '//trim(why)
      return
    end if
    call c_patch_contiguous(patch, int(lo, c_int), int(hi, c_int), int(ghost, c_int), address, int(type, c_int), &
                            int(ncomp, c_int), int(interleaved, c_int))
    status = POVSTREAM_OK
    if (present(errmsg)) errmsg = ''
  end function fill_patch

  ! A Fortran string as a NUL-terminated C string (trailing blanks are Fortran's padding, not the name's).
  function c_string(s) result(c)
    character(len=*), intent(in) :: s
    character(kind=c_char, len=:), allocatable :: c
    c = trim(s)//c_null_char
  end function c_string

  function from_c_chars(chars) result(s)
    character(kind=c_char), intent(in) :: chars(:)
    character(len=:), allocatable :: s
    integer :: i, n
    n = 0
    do while (n < size(chars))
      if (chars(n + 1) == c_null_char) exit
      n = n + 1
    end do
    allocate (character(len=n) :: s)
    do i = 1, n
      s(i:i) = chars(i)
    end do
  end function from_c_chars

end module povstream
