# A solver built with a plain Makefile and pkg-config, nothing else: consumer/attach.c with mpicc and
# fortran/attach.f90 with mpif90 (tests/install/run.sh sets PKG_CONFIG_PATH to an install's lib/pkgconfig).
#   make -f tests/install/makefile/Makefile      (the programs are written to the current directory)
SRC := $(dir $(abspath $(lastword $(MAKEFILE_LIST))))..

ifeq ($(shell pkg-config --exists povstream-adaptor && echo yes),)
$(error pkg-config finds no povstream-adaptor: set PKG_CONFIG_PATH to PREFIX/lib/pkgconfig)
endif

CC = mpicc
FC = mpif90
CFLAGS = -O2 -Wall $(shell pkg-config --cflags povstream-adaptor)
LDLIBS = $(shell pkg-config --libs povstream-adaptor)
FFLAGS = -O2 -Wall $(shell pkg-config --cflags povstream-adaptor-fortran)
FLIBS = $(shell pkg-config --libs povstream-adaptor-fortran)

all: attach_c attach_f

attach_c: $(SRC)/consumer/attach.c
	$(CC) $(CFLAGS) -o $@ $< $(LDLIBS)

attach_f: $(SRC)/fortran/attach.f90
	$(FC) $(FFLAGS) -o $@ $< $(FLIBS)

.PHONY: all
