"""The compiled core of the fast scheme (``fmu_src/native/``): ``layout`` (state array
layout, no library needed) and ``binding`` (the ctypes binding; importing it loads
``libtwcore``, an ImportError saying how to build it if it is missing)."""
