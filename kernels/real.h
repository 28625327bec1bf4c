/* flowlight: the working precision of a kernel, `real` (lpv.cl and lpv_geometry.cl
   #include it; flowlight/backends/opencl/program.py expands it): double where the
   host defines USE_DOUBLE (the config's float64), float otherwise. */

#ifdef USE_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
#else
typedef float real;
#endif
