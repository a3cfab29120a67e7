# The DDS edge: IDL <-> domain conversions (and, next, the transport). Links Cyclone; the
# pure cores never do.
skein_library(skein_dds SOURCES src/convert.cpp DEPS skein_agent skein_idl)
