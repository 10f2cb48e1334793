! A toy Fortran solver attached with module povstream, the twin of consumer/attach.c: each rank owns a slab
! in z of a 16 x 16 x 8N domain and hands a density rho(x, y, z) (one ghost layer, x fastest) to povstream
! every step. The values are attach.c's, element for element, so the frames' df3 files must be the C
! consumer's byte for byte. It also checks the module's error paths. Exit 0 only if every check passed
! and every written frame was delivered, on every rank.
program attach_f
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: error_unit
  use mpi
  use povstream
  implicit none
  integer, parameter :: nx = 16, ny = 16, nz = 8
  type(povstream_adaptor) :: vis, none
  type(povstream_patch) :: patch, flag_patch, vector_patch, bad
  type(povstream_frame_stats) :: stats, final
  real(c_double), allocatable, target :: rho(:, :, :), u(:, :, :, :)
  integer(c_int16_t), allocatable, target :: flags(:, :, :)
  character(len=512) :: prm, arg, err
  integer :: ierr, rank, nranks, ix, iy, iz, lo(3), hi(3), s, all_ok, my_ok
  integer(c_int64_t) :: step, steps
  logical :: ok

  call MPI_Init(ierr)
  call MPI_Comm_rank(MPI_COMM_WORLD, rank, ierr)
  call MPI_Comm_size(MPI_COMM_WORLD, nranks, ierr)
  if (command_argument_count() /= 2) then
    write (error_unit, '(a)') 'usage: attach_f FILE.prm STEPS'
    call MPI_Abort(MPI_COMM_WORLD, 2, ierr)
  end if
  call get_command_argument(1, prm)
  call get_command_argument(2, arg)
  read (arg, *) steps
  ok = .true.
  lo = [1, 1, nz*rank + 1]
  hi = [nx, ny, nz*(rank + 1)]
  allocate (rho(0:nx + 1, 0:ny + 1, 0:nz + 1), flags(0:nx + 1, 0:ny + 1, 0:nz + 1))
  allocate (u(3, 0:nx + 1, 0:ny + 1, 0:nz + 1))
  flags = 0_c_int16_t
  u = 0

  ! A parameter file that does not exist: every rank is told, with the file's name.
  if (povstream_open(vis, trim(prm)//'.missing', MPI_COMM_WORLD, [nx, ny, nz*nranks], err) /= POVSTREAM_ERROR) &
    call check(.false., 'open of a missing parameter file did not fail')
  call check(index(err, '.missing') > 0, 'open error does not name the file: '//trim(err))
  call check(povstream_last_error(none) == 'no adaptor', 'last_error of a handle never opened')
  ! The solver's dx reaches the C API: one that is not a cell size is refused.
  if (povstream_open(vis, prm, MPI_COMM_WORLD, [nx, ny, nz*nranks], err, dx=0.0_c_double) /= POVSTREAM_ERROR) &
    call check(.false., 'open with dx 0 did not fail')
  call check(index(err, 'dx must be positive') > 0, 'dx error: '//trim(err))

  if (povstream_open(vis, prm, MPI_COMM_WORLD, [nx, ny, nz*nranks], err) /= POVSTREAM_OK) then
    write (error_unit, '(a, i0, 2a)') 'attach_f rank ', rank, ': ', trim(err)
    call MPI_Abort(MPI_COMM_WORLD, 1, ierr)
  end if
  call check(povstream_needs_field(vis, 'FIELD_DENS'), 'the scene needs FIELD_DENS')
  call check(.not. povstream_needs_field(vis, 'FIELD_VELOCITY'), 'the scene does not need FIELD_VELOCITY')

  ! The solver names its flags as it registers them (default integer or c_int64_t bits, unsigned).
  call check(povstream_name_flag(vis, 'FLAG_FIELD', 'NoSlip', 2) == POVSTREAM_OK, povstream_last_error(vis))
  call check(povstream_name_flag(vis, 'FLAG_FIELD', 'Top', ibset(0_c_int32_t, 31)) == POVSTREAM_OK, &
             povstream_last_error(vis))
  call check(povstream_name_flag(vis, 'FLAG_FIELD', 'TOP', 2147483648_c_int64_t) == POVSTREAM_OK, &
             'the same bits again: '//povstream_last_error(vis))
  call check(povstream_name_flag(vis, 'FLAG_FIELD', 'top', 1_c_int64_t) == POVSTREAM_ERROR, 'Top renamed')
  call check(index(povstream_last_error(vis), 'Top is already 2147483648') > 0, &
             'rename error: '//povstream_last_error(vis))
  call check(povstream_name_flag(vis, 'FLAG_FIELD', 'Zero', 0) == POVSTREAM_ERROR, 'bits 0 taken')

  ! The patch helper refuses an array that is not the block with its ghost layers, and a section.
  call check(povstream_patch_contiguous(bad, lo, hi + [0, 0, 1], 1, rho, err) == POVSTREAM_ERROR, &
             'a block one cell longer than the array was accepted')
  call check(index(err, 'needs 18 x 18 x 11') > 0, 'shape error: '//trim(err))
  call check(.not. c_associated(bad%data), 'a refused patch has data')
  call check(povstream_patch_contiguous(bad, [1, 1, 1], [nx/2, ny, nz], 0, rho(1:nx:2, 1:ny, 1:nz), err) &
             == POVSTREAM_ERROR, 'a strided section was accepted')
  call check(index(err, 'not contiguous') > 0, 'section error: '//trim(err))
  call check(povstream_patch_contiguous(patch, lo, hi, 1, rho) == POVSTREAM_OK, 'patch of rho')
  call check(patch%stride_x == 1 .and. patch%stride_y == nx + 2 .and. patch%stride_z == (nx + 2)*(ny + 2), &
             'rho(x, y, z) has x fastest')
  call check(patch%type == POVSTREAM_FLOAT64 .and. patch%components == 1, 'rho is one float64')
  call check(povstream_patch_contiguous(flag_patch, lo, hi, 1, flags) == POVSTREAM_OK, 'patch of flags')
  call check(flag_patch%type == POVSTREAM_UINT16, 'integer(c_int16_t) flags are UINT16')
  call check(povstream_patch_contiguous(vector_patch, lo, hi, 1, u, .true.) == POVSTREAM_OK, 'patch of u')
  call check(vector_patch%components == 3 .and. vector_patch%stride_c == 1 .and. vector_patch%stride_x == 3, &
             'u(3, x, y, z) is interleaved')

  ! A put outside a frame is an error the adaptor names.
  call check(povstream_put_field(vis, 'FIELD_DENS', patch) == POVSTREAM_ERROR, 'put_field outside a frame')
  call check(index(povstream_last_error(vis), 'outside a frame') > 0, 'last_error: '//povstream_last_error(vis))

  do step = 0, steps - 1
    do iz = 0, nz + 1
      do iy = 0, ny + 1
        do ix = 0, nx + 1  ! attach.c's value of element i, in the same element order
          rho(ix, iy, iz) = 1.0d0 + 0.001d0*real(mod(ix + (nx + 2)*(iy + (ny + 2)*iz) + step, 7_c_int64_t), c_double)
        end do
      end do
    end do
    if (mod(step, 2_c_int64_t) == 0) then
      s = povstream_begin_frame(vis, step)
    else
      s = povstream_begin_frame(vis, int(step))  ! a default integer step works too
    end if
    if (s == 1) then
      call check(povstream_put_field(vis, 'FIELD_DENS', patch) == POVSTREAM_OK, povstream_last_error(vis))
      call check(povstream_put_field(vis, 'FIELD_VELOCITY', vector_patch) == POVSTREAM_OK, &
                 povstream_last_error(vis))
      call check(povstream_put_flags(vis, 'FLAG_FIELD', flag_patch) == POVSTREAM_OK, povstream_last_error(vis))
      call check(povstream_end_frame(vis, stats) /= POVSTREAM_ERROR, povstream_last_error(vis))
    else
      call check(s == 0, 'begin_frame: '//povstream_last_error(vis))
    end if
  end do
  ! After the flag field's first put_flags its names are fixed.
  call check(povstream_name_flag(vis, 'FLAG_FIELD', 'Fluid', 1) == POVSTREAM_ERROR, 'named after put_flags')
  call check(index(povstream_last_error(vis), 'FLAG_FIELD was already put') > 0, &
             'late name_flag: '//povstream_last_error(vis))
  call povstream_close(vis, final)
  call check(.not. c_associated(vis%ptr), 'closed handle')
  call povstream_close(vis)  ! a no-op

  call check(final%frames_produced == (steps + 4)/5, 'frames produced')
  call check(final%frames_sent == final%frames_produced .and. final%frames_dropped == 0, 'frames sent')
  call check(final%frames_delivered == final%frames_produced, 'frames delivered')
  call check(final%objects_rejected == 0, 'objects rejected')
  call check(stats%frame == final%frames_produced - 1, 'stats of the last end_frame')
  if (.not. ok) write (error_unit, '(a, i0, a, 4(i0, 1x))') 'attach_f rank ', rank, &
    ': produced, sent, delivered, dropped ', final%frames_produced, final%frames_sent, final%frames_delivered, &
    final%frames_dropped
  my_ok = merge(1, 0, ok)
  call MPI_Allreduce(my_ok, all_ok, 1, MPI_INTEGER, MPI_MIN, MPI_COMM_WORLD, ierr)
  call MPI_Finalize(ierr)
  if (all_ok /= 1) error stop 1

contains

  subroutine check(condition, what)
    logical, intent(in) :: condition
    character(len=*), intent(in) :: what
    if (.not. condition) then
      write (error_unit, '(a, i0, 2a)') 'attach_f rank ', rank, ': FAILED: ', what
      ok = .false.
    end if
  end subroutine check

end program attach_f
