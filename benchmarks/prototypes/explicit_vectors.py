import numpy as np, pyopencl as cl, time, sys
ctx = cl.create_some_context(False); q = cl.CommandQueue(ctx)
n = 128
src = r'''
#pragma OPENCL FP_CONTRACT OFF
#define SY (N+2)
#define SZ ((N+2)*(N+2))
#define OFFS A(-1,-1,0) A(-1,-1,1) A(-1,0,-1) A(-1,0,0) A(-1,0,1) A(-1,1,-1) A(-1,1,0) A(-1,1,1) \
  A(0,-1,-1) A(0,-1,0) A(0,-1,1) A(0,0,-1) A(0,0,1) A(0,1,-1) A(0,1,0) A(0,1,1) \
  A(1,-1,-1) A(1,-1,0) A(1,-1,1) A(1,0,-1) A(1,0,0) A(1,0,1) A(1,1,-1) A(1,1,0) A(1,1,1)
kernel void plain(global const float* restrict L, global float* restrict O, global const float* restrict T) {
  int x = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
  int ip = (z+1)*SZ + (y+1)*SY + x+1;
  float s = L[ip-SZ-SY-1];
  #define A(dz,dy,dx) s = s + L[ip + dz*SZ + dy*SY + dx];
  OFFS
  #undef A
  O[ip] = T[(z*N+y)*N+x] * (s * (1.0f/26));
}
kernel void vec(global const float* restrict L, global float* restrict O, global const float* restrict T) {
  int x = get_global_id(0) * W, y = get_global_id(1), z = get_global_id(2);
  int ip = (z+1)*SZ + (y+1)*SY + x+1;
  VT s = VLOAD(0, L + ip-SZ-SY-1);
  #define A(dz,dy,dx) s = s + VLOAD(0, L + ip + dz*SZ + dy*SY + dx);
  OFFS
  VSTORE(VLOAD(0, T + (z*N+y)*N+x) * (s * (1.0f/26)), 0, O + ip);
}
'''
mf = cl.mem_flags
Lh = np.random.rand((n+2)**3).astype(np.float32)
L = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=Lh)
T = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.random.rand(n**3).astype(np.float32))
outs = []
for W in (1, 4, 8, 16):
    prg = cl.Program(ctx, src).build(options=[f"-DN={n}", f"-DW={W}", f"-DVT=float{W}", f"-DVLOAD=vload{W}", f"-DVSTORE=vstore{W}"] if W > 1 else [f"-DN={n}", "-DW=1", "-DVT=float", "-DVLOAD(o,p)=(*(p))", "-DVSTORE(v,o,p)=(*(p)=(v))"])
    O = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=np.zeros_like(Lh))
    name = "plain" if W == 1 else "vec"
    k = cl.Kernel(prg, name); k.set_args(L, O, T)
    for ls in [(128 // W, 2, 1), (max(1, 64 // W), 1, 1), (max(1,16//W), 4, 1)]:
        g = (n // W, n, n)
        cl.enqueue_nd_range_kernel(q, k, g, ls); q.finish()
        best = 1e9
        for r in range(3):
            t = time.perf_counter()
            for _ in range(10): cl.enqueue_nd_range_kernel(q, k, g, ls)
            q.finish(); best = min(best, (time.perf_counter() - t) / 10)
        print(name, W, ls, f"{best*1e3:.2f} ms {n**3/best/1e9:.2f} Gcells/s")
    a = np.empty_like(Lh); cl.enqueue_copy(q, a, O); outs.append(a)
print("same:", all(np.array_equal(outs[0], o) for o in outs))
