# Builds and runs the C example against freshly generated code.
#   make run                      # generate winged_cone.{c,h}, build, run
#   make run DYNSURF=/path/to/dynsurf

DYNSURF ?= cargo run --quiet -p dynsurf-verify --bin dynsurf --
MODEL ?= ../../generated/models/winged_cone.rs
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -Werror

.PHONY: run clean

run: main
	./main

main: main.c winged_cone.c winged_cone.h
	$(CC) $(CFLAGS) -o $@ main.c winged_cone.c -lm

winged_cone.c winged_cone.h: $(MODEL)
	$(DYNSURF) generate $(MODEL) --lang c -o winged_cone.c

clean:
	rm -f main winged_cone.c winged_cone.h
