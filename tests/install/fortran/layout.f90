! The layout check: every bind(C) type of module povstream has the size and member offsets of its C
! struct in the installed adaptor.h (layout.c), so C never writes past or beside a Fortran variable; and an
! object's id reaches C as the uint64 of its bit pattern.
program layout
  use, intrinsic :: iso_c_binding
  use povstream
  implicit none
  interface
    integer(c_int) function povstream_layout_c(out) bind(C)
      import :: c_int, c_int64_t
      integer(c_int64_t), intent(out) :: out(*)
    end function povstream_layout_c
    integer(c_int) function povstream_layout_ids(last, high) bind(C)
      import :: c_int, povstream_object
      type(povstream_object), intent(in) :: last, high
    end function povstream_layout_ids
  end interface
  type(povstream_patch), target :: p
  type(povstream_frame_stats), target :: s
  type(povstream_object), target :: o, last, high
  integer(c_int64_t) :: c(64), f(35)
  character(len=24) :: names(35)
  integer :: n, i, bad

  names = [character(len=24) :: 'patch size', 'patch%lo', 'patch%hi', 'patch%ghost', 'patch%data', &
           'patch%type', 'patch%components', 'patch%stride_x', 'patch%stride_y', 'patch%stride_z', &
           'patch%stride_c', 'stats%frame', 'stats%dropped', 'stats%frames_produced', 'stats%frames_sent', &
           'stats%frames_dropped', 'stats%bytes_sent', 'stats%bytes_in_flight', 'stats%seconds', &
           'stats%frames_delivered', 'stats%objects_rejected', 'stats%server_alive', &
           'stats%reconnects', 'stats%redirects', 'stats size', 'object size', 'object%id', &
           'object%shape', 'object%vis_type', 'object%size', 'object%position', 'object%rotation', &
           'object%velocity', 'object%angular_velocity', 'object%force']
  f = [c_sizeof(p), at(c_loc(p%lo), c_loc(p)), at(c_loc(p%hi), c_loc(p)), at(c_loc(p%ghost), c_loc(p)), &
       at(c_loc(p%data), c_loc(p)), at(c_loc(p%type), c_loc(p)), at(c_loc(p%components), c_loc(p)), &
       at(c_loc(p%stride_x), c_loc(p)), at(c_loc(p%stride_y), c_loc(p)), at(c_loc(p%stride_z), c_loc(p)), &
       at(c_loc(p%stride_c), c_loc(p)), &
       at(c_loc(s%frame), c_loc(s)), at(c_loc(s%dropped), c_loc(s)), at(c_loc(s%frames_produced), c_loc(s)), &
       at(c_loc(s%frames_sent), c_loc(s)), at(c_loc(s%frames_dropped), c_loc(s)), &
       at(c_loc(s%bytes_sent), c_loc(s)), at(c_loc(s%bytes_in_flight), c_loc(s)), &
       at(c_loc(s%seconds), c_loc(s)), at(c_loc(s%frames_delivered), c_loc(s)), &
       at(c_loc(s%objects_rejected), c_loc(s)), at(c_loc(s%server_alive), c_loc(s)), &
       at(c_loc(s%reconnects), c_loc(s)), at(c_loc(s%redirects), c_loc(s)), c_sizeof(s), &
       c_sizeof(o), at(c_loc(o%id), c_loc(o)), at(c_loc(o%shape), c_loc(o)), at(c_loc(o%vis_type), c_loc(o)), &
       at(c_loc(o%size), c_loc(o)), at(c_loc(o%position), c_loc(o)), at(c_loc(o%rotation), c_loc(o)), &
       at(c_loc(o%velocity), c_loc(o)), at(c_loc(o%angular_velocity), c_loc(o)), at(c_loc(o%force), c_loc(o))]
  n = povstream_layout_c(c)
  bad = 0
  do i = 1, n
    if (c(i) /= -1 .and. c(i) /= f(i)) then
      print '(a, a, i0, a, i0)', trim(names(i)), ': C ', c(i), ', Fortran ', f(i)
      bad = bad + 1
    end if
  end do
  if (bad > 0) error stop 1
  ! An id is C's uint64_t: its bit pattern travels, so ids of 2**63 and more are negative numbers here.
  last%id = -1_c_int64_t
  high%id = ibset(5_c_int64_t, 63)
  if (povstream_layout_ids(last, high) /= 1) then
    print '(a)', 'object%id: C does not read the uint64 ids 2**64 - 1 and 2**63 + 5 from their bit patterns'
    error stop 1
  end if
  if (n < size(f)) then
    print '(i0, a)', n, ' sizes and offsets agree (adaptor.h has no povstream_object: its layout is not compared)'
  else
    print '(i0, a)', n, ' sizes and offsets agree'
  end if

contains

  integer(c_int64_t) function at(member, base)
    type(c_ptr), intent(in) :: member, base
    at = int(transfer(member, 0_c_intptr_t) - transfer(base, 0_c_intptr_t), c_int64_t)
  end function at

end program layout
