import numpy as np, pyopencl as cl, time
ctx = cl.create_some_context(False); q = cl.CommandQueue(ctx)
n = 1024; TX, TY = 64, 8
src = r'''
#pragma OPENCL FP_CONTRACT OFF
#define S (N+2)
kernel void plain(global const float* restrict L, global float* restrict O, global const float* restrict T) {
  int x = get_global_id(0), y = get_global_id(1); int ip = (y+1)*S + x+1;
  float s = L[ip-S]; s = s + L[ip-1]; s = s + L[ip+1]; s = s + L[ip+S];
  O[ip] = T[y*N+x] * (s * 0.25f);
}
/* two iterations per pass: a (TX+4) x (TY+4) tile of L in local memory, the first
   iteration on (TX+2) x (TY+2) (halo cells outside the grid stay dark), the second on TX x TY */
kernel void two(global const float* restrict L, global float* restrict O, global const float* restrict T) {
  local float a[TY+4][TX+4]; local float b[TY+2][TX+2];
  const int lx = get_local_id(0), ly = get_local_id(1);
  const int x0 = get_group_id(0)*TX - 2, y0 = get_group_id(1)*TY - 2;   /* grid coords of a[0][0] */
  for (int j = ly; j < TY+4; j += TY) for (int i = lx; i < TX+4; i += TX) {
    int gx = x0 + i, gy = y0 + j;
    a[j][i] = (gx >= -1 && gx <= N && gy >= -1 && gy <= N) ? L[(gy+1)*S + gx+1] : 0.0f;
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int j = ly; j < TY+2; j += TY) for (int i = lx; i < TX+2; i += TX) {
    int gx = x0 + 1 + i, gy = y0 + 1 + j;
    float s = a[j][i+1]; s = s + a[j+1][i]; s = s + a[j+1][i+2]; s = s + a[j+2][i+1];
    bool in = gx >= 0 && gx < N && gy >= 0 && gy < N;
    b[j][i] = in ? T[gy*N+gx] * (s * 0.25f) : 0.0f;
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  int gx = x0 + 2 + lx, gy = y0 + 2 + ly;
  float s = b[ly][lx+1]; s = s + b[ly+1][lx]; s = s + b[ly+1][lx+2]; s = s + b[ly+2][lx+1];
  O[(gy+1)*S + gx+1] = T[gy*N+gx] * (s * 0.25f);
}
'''
prg = cl.Program(ctx, src).build(options=[f"-DN={n}", f"-DTX={TX}", f"-DTY={TY}"])
mf = cl.mem_flags
Lh = np.zeros((n+2)**2, np.float32); Lh.reshape(n+2,n+2)[1:-1,1:-1] = np.random.rand(n,n)
Th = np.random.rand(n*n).astype(np.float32)
L = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=Lh)
M = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=Lh)
O1 = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=Lh); O2 = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=Lh)
T = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=Th)
plain_k, two_k = cl.Kernel(prg, "plain"), cl.Kernel(prg, "two")
def plain2():
    plain_k(q, (n, n), (64, 1), L, M, T); plain_k(q, (n, n), (64, 1), M, O1, T)
def two():
    two_k(q, (n, n), (TX, TY), L, O2, T)
for name, f in [("plain x2", plain2), ("two-in-one", two)]:
    f(); q.finish(); t = time.perf_counter()
    for _ in range(10): f()
    q.finish(); dt = (time.perf_counter() - t) / 10 / 2
    print(name, f"{dt*1e3:.3f} ms per iteration, {n*n/dt/1e9:.2f} Gcells/s")
a = np.empty_like(Lh); b = np.empty_like(Lh); cl.enqueue_copy(q, a, O1); cl.enqueue_copy(q, b, O2)
print("same:", np.array_equal(a, b))
