"""One-to-all Dijkstra of scipy.sparse.csgraph on the 1024² 8-connected grid written as a
graph, with the same random cell costs as `benches/planners.rs` (graph_one_to_all): the
side-by-side number of BENCHMARKS.md's graph section. Run: python bench/peers/graph_scipy.py"""
import time, numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
n=1024
# the bench's random costs (same LCG)
s=42; vals=np.empty(n*n)
M=(1<<64)-1
for i in range(n*n):
    s=(s*6364136223846793005+1442695040888963407)&M
    vals[i]=1.0+9.0*((s>>11)/(1<<53))
rows=[];cols=[];w=[]
idx=np.arange(n*n).reshape(n,n)
for dr,dc in [(-1,0),(1,0),(0,-1),(0,1),(-1,-1),(-1,1),(1,-1),(1,1)]:
    r0,r1=max(0,-dr),min(n,n-dr); c0,c1=max(0,-dc),min(n,n-dc)
    x=idx[r0:r1,c0:c1].ravel(); y=idx[r0+dr:r1+dr,c0+dc:c1+dc].ravel()
    L=np.sqrt(2) if dr and dc else 1.0
    rows.append(x);cols.append(y);w.append(L*(vals[x]+vals[y])/2)
G=csr_matrix((np.concatenate(w),(np.concatenate(rows),np.concatenate(cols))),shape=(n*n,n*n))
best=1e9
for _ in range(5):
    t=time.perf_counter(); d=dijkstra(G,indices=0); best=min(best,time.perf_counter()-t)
print(f"scipy {best*1000:.1f} ms, d[last]={d[-1]:.6f}, edges={G.nnz}")
