/* Anchor: the generated skein.c is compiled into this library. */
