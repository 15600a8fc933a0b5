# Builds the example and the library object for @{prefix}.c (@{precision} precision).
#   make            ./example            (demo run: ./example; sanitizer: make sanitize)
#   make lib        @{prefix}.o               (the object to link into firmware)
#   make analyze    Frama-C EVA over the input domain of @{prefix}.h (analyze.sh, analysis.c)
#   make OPT=-O3    (on x86-64 the d = 1 update is about 25 % faster at -O3; see docs/codegen.md)
#   make lib CFLAGS="-O3 -march=native"   (your flags; SEMANTICS is still appended after them)
CC      ?= cc
WARN    ?= -pedantic -Wall -Wextra -Werror
OPT     ?= -O2
CFLAGS  ?= $(OPT) $(WARN)
# The flags the numbers depend on, appended after CFLAGS in every rule, so no CFLAGS can drop
# them (the last of two contrary flags wins): C99; no fused multiply-add, so results round as in
# symadapt's evaluation; and every value-changing part of -ffast-math / -Ofast undone (NaN and
# inf tests, signed zeros, no reassociation, no reciprocals). Not undone: -Ofast or -ffast-math
# at link time of an executable, which links crtfastmath (flush-to-zero); `make lib` links nothing.
SEMANTICS = @{semantic_flags}
LDLIBS  ?= -lm
SANITIZE = -fsanitize=address,undefined,float-divide-by-zero -fno-sanitize-recover=all -g

.PHONY: all lib run sanitize analyze clean
all: example

lib: @{prefix}.o

@{prefix}.o: @{prefix}.c @{prefix}.h
	$(CC) $(CFLAGS) $(SEMANTICS) -c @{prefix}.c -o $@@

example: main.c @{prefix}.o @{prefix}.h
	$(CC) $(CFLAGS) $(SEMANTICS) main.c @{prefix}.o -o $@@ $(LDLIBS)

run: example
	./example

example_sanitize: main.c @{prefix}.c @{prefix}.h
	$(CC) -O1 $(WARN) $(SEMANTICS) $(SANITIZE) main.c @{prefix}.c -o $@@ $(LDLIBS)

sanitize: example_sanitize
	./example_sanitize --stress 100000

analyze: @{prefix}.c @{prefix}.h analysis.c analyze.sh
	sh analyze.sh

clean:
	rm -f example example_sanitize @{prefix}.o eva.log eva.csv
