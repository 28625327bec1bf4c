import numpy as np, pyopencl as cl, time, sys
ctx = cl.create_some_context(False); q = cl.CommandQueue(ctx)
n = 128
B = int(sys.argv[1]) if len(sys.argv) > 1 else 16
src = r'''
#pragma OPENCL FP_CONTRACT OFF
#define SY (N+2)
#define SZ ((N+2)*(N+2))
kernel void plain(global const float* restrict L, global float* restrict O, global const float* restrict T) {
  int x = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
  int ip = (z+1)*SZ + (y+1)*SY + x+1;
  float s = L[ip-SZ-SY-1];
  #define A(dz,dy,dx) s = s + L[ip + dz*SZ + dy*SY + dx];
  A(-1,-1,0) A(-1,-1,1) A(-1,0,-1) A(-1,0,0) A(-1,0,1) A(-1,1,-1) A(-1,1,0) A(-1,1,1)
  A(0,-1,-1) A(0,-1,0) A(0,-1,1) A(0,0,-1) A(0,0,1) A(0,1,-1) A(0,1,0) A(0,1,1)
  A(1,-1,-1) A(1,-1,0) A(1,-1,1) A(1,0,-1) A(1,0,0) A(1,0,1) A(1,1,-1) A(1,1,0) A(1,1,1)
  O[ip] = T[(z*N+y)*N+x] * (s * (1.0f/26));
}
kernel void march(global const float* restrict L, global float* restrict O, global const float* restrict T) {
  int x = get_global_id(0), y = get_global_id(1), z0 = get_global_id(2) * B;
  int ip = (z0+1)*SZ + (y+1)*SY + x+1;
  #define ROW(p, dy) const float p##m = L[q + dy*SY - 1], p##c = L[q + dy*SY], p##p = L[q + dy*SY + 1];
  int q = ip - SZ;
  float am_m = L[q-SY-1], am_c = L[q-SY], am_p = L[q-SY+1], a0_m = L[q-1], a0_c = L[q], a0_p = L[q+1], ap_m = L[q+SY-1], ap_c=L[q+SY], ap_p = L[q+SY+1];
  q = ip;
  float bm_m = L[q-SY-1], bm_c = L[q-SY], bm_p = L[q-SY+1], b0_m = L[q-1], b0_c = L[q], b0_p = L[q+1], bp_m = L[q+SY-1], bp_c=L[q+SY], bp_p = L[q+SY+1];
  for (int k = 0; k < B; ++k) {
    q = ip + SZ;
    float cm_m = L[q-SY-1], cm_c = L[q-SY], cm_p = L[q-SY+1], c0_m = L[q-1], c0_c = L[q], c0_p = L[q+1], cp_m = L[q+SY-1], cp_c=L[q+SY], cp_p = L[q+SY+1];
    float s = am_m; s = s + am_c; s = s + am_p; s = s + a0_m; s = s + a0_c; s = s + a0_p; s = s + ap_m; s = s + ap_c; s = s + ap_p;
    s = s + bm_m; s = s + bm_c; s = s + bm_p; s = s + b0_m; s = s + b0_p; s = s + bp_m; s = s + bp_c; s = s + bp_p;
    s = s + cm_m; s = s + cm_c; s = s + cm_p; s = s + c0_m; s = s + c0_c; s = s + c0_p; s = s + cp_m; s = s + cp_c; s = s + cp_p;
    O[ip] = T[((z0+k)*N+y)*N+x] * (s * (1.0f/26));
    am_m=bm_m; am_c=bm_c; am_p=bm_p; a0_m=b0_m; a0_c=b0_c; a0_p=b0_p; ap_m=bp_m; ap_c=bp_c; ap_p=bp_p;
    bm_m=cm_m; bm_c=cm_c; bm_p=cm_p; b0_m=c0_m; b0_c=c0_c; b0_p=c0_p; bp_m=cp_m; bp_c=cp_c; bp_p=cp_p;
    ip += SZ;
  }
}
'''
prg = cl.Program(ctx, src).build(options=[f"-DN={n}", f"-DB={B}"])
mf = cl.mem_flags
Lh = np.random.rand((n+2)**3).astype(np.float32)
L = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=Lh)
O1 = cl.Buffer(ctx, mf.READ_WRITE, Lh.nbytes); O2 = cl.Buffer(ctx, mf.READ_WRITE, Lh.nbytes)
T = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ones(n**3, np.float32))
for name, out, g in [("plain", O1, (n, n, n)), ("march", O2, (n, n, n // B))]:
    k = getattr(prg, name); k.set_args(L, out, T)
    for ls in [(64,1,1),(128,1,1),(32,4,1)]:
        cl.enqueue_nd_range_kernel(q, k, g, ls); q.finish()
        t = time.perf_counter()
        for _ in range(20): cl.enqueue_nd_range_kernel(q, k, g, ls)
        q.finish(); dt = (time.perf_counter() - t) / 20
        print(name, B, ls, f"{dt*1e3:.2f} ms {n**3/dt/1e9:.2f} Gcells/s")
a = np.empty_like(Lh); b = np.empty_like(Lh)
cl.enqueue_copy(q, a, O1); cl.enqueue_copy(q, b, O2)
sl = np.zeros((n+2,)*3, bool); sl[1:-1,1:-1,1:-1] = True
print("same:", np.array_equal(a.reshape((n+2,)*3)[sl], b.reshape((n+2,)*3)[sl]))
