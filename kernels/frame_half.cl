/* flowlight: the resident frame with float16 storage (flowlight.backends.opencl.frame).

     widen   the padded planar light, stored as binary16, to float32 (exact: every half
             is a float), for frame.cl's emission kernel to read the further bounces'
             light at the start of the frame as it reads float32 storage

   No defines. One work-item a value; count values. */

kernel void widen(global const half* restrict src, global float* restrict dst, const int count)
{
    const int i = get_global_id(0);
    if (i < count)
        dst[i] = vload_half(i, src);
}
