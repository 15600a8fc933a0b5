# Builds the example and the library object for @{prefix}.c (@{precision} precision).
#   make            ./example            (demo run: ./example; sanitizer: make sanitize)
#   make lib        @{prefix}.o               (the object to link into firmware)
#   make analyze    Frama-C EVA over the input domain of @{prefix}.h (analyze.sh, analysis.c)
#   make OPT=-O3    (on x86-64 the d = 1 update is about 25 % faster at -O3; see docs/codegen.md)
CC      ?= cc
CSTD    ?= -std=c99
WARN    ?= -pedantic -Wall -Wextra -Werror
OPT     ?= -O2
# -ffp-contract=off: no fused multiply-add, so results round as in symadapt's evaluation
CFLAGS  ?= $(OPT) $(CSTD) $(WARN) -ffp-contract=off
LDLIBS  ?= -lm
SANITIZE = -fsanitize=address,undefined,float-divide-by-zero -fno-sanitize-recover=all -g

.PHONY: all lib run sanitize analyze clean
all: example

lib: @{prefix}.o

@{prefix}.o: @{prefix}.c @{prefix}.h
	$(CC) $(CFLAGS) -c @{prefix}.c -o $@@

example: main.c @{prefix}.o @{prefix}.h
	$(CC) $(CFLAGS) main.c @{prefix}.o -o $@@ $(LDLIBS)

run: example
	./example

example_sanitize: main.c @{prefix}.c @{prefix}.h
	$(CC) -O1 $(CSTD) $(WARN) $(SANITIZE) main.c @{prefix}.c -o $@@ $(LDLIBS)

sanitize: example_sanitize
	./example_sanitize --stress 100000

analyze: @{prefix}.c @{prefix}.h analysis.c analyze.sh
	sh analyze.sh

clean:
	rm -f example example_sanitize @{prefix}.o eva.log eva.csv
