"""Dense meshes for benches/dense.sh, written as binary STL (20 mm radius):

  ico N    the icosphere of N subdivisions of the icosahedron (20 * 4**N triangles), every vertex on
           the sphere (the worst case: every vertex is a hull vertex);
  uv T     a UV sphere of about T triangles;
  scan T   a scan-like mesh of about T triangles: an ellipsoid with semi-axes 1, 0.7 and 0.45 whose
           vertices are moved radially by up to 0.4 % at random (seed 1), like a scan's noise.

Usage: python3 benches/dense_meshes.py KIND N OUT.stl
"""
import sys, math, random, struct
def icosphere(n_sub):
    t=(1+5**0.5)/2
    v=[(-1,t,0),(1,t,0),(-1,-t,0),(1,-t,0),(0,-1,t),(0,1,t),(0,-1,-t),(0,1,-t),(t,0,-1),(t,0,1),(-t,0,-1),(-t,0,1)]
    v=[tuple(c/math.sqrt(sum(x*x for x in p)) for c in p) for p in v]
    f=[(0,11,5),(0,5,1),(0,1,7),(0,7,10),(0,10,11),(1,5,9),(5,11,4),(11,10,2),(10,7,6),(7,1,8),(3,9,4),(3,4,2),(3,2,6),(3,6,8),(3,8,9),(4,9,5),(2,4,11),(6,2,10),(8,6,7),(9,8,1)]
    for _ in range(n_sub):
        cache={}; nf=[]
        def mid(a,b):
            k=(min(a,b),max(a,b))
            if k in cache: return cache[k]
            p=[(v[a][i]+v[b][i])/2 for i in range(3)]; l=math.sqrt(sum(x*x for x in p))
            v.append(tuple(x/l for x in p)); cache[k]=len(v)-1; return cache[k]
        for a,b,c in f:
            ab,bc,ca=mid(a,b),mid(b,c),mid(c,a)
            nf+= [(a,ab,ca),(b,bc,ab),(c,ca,bc),(ab,bc,ca)]
        f=nf
    return v,f
def uv(nu,nv,noise=0.0,axes=(1,1,1),seed=1):
    rnd=random.Random(seed)
    v=[(0,0,axes[2])]
    for i in range(1,nv):
        th=math.pi*i/nv
        for j in range(nu):
            ph=2*math.pi*j/nu
            r=1+noise*rnd.uniform(-1,1)
            v.append((axes[0]*r*math.sin(th)*math.cos(ph),axes[1]*r*math.sin(th)*math.sin(ph),axes[2]*r*math.cos(th)))
    v.append((0,0,-axes[2])); bot=len(v)-1
    f=[]
    for j in range(nu): f.append((0,1+j,1+(j+1)%nu))
    for i in range(nv-2):
        for j in range(nu):
            a=1+i*nu+j; b=1+i*nu+(j+1)%nu; c=a+nu; d=b+nu
            f+= [(a,c,d),(a,d,b)]
    base=1+(nv-2)*nu
    for j in range(nu): f.append((bot,base+(j+1)%nu,base+j))
    return v,f
def write_stl(path,v,f,scale=20.0):
    with open(path,'wb') as o:
        o.write(b'\0'*80); o.write(struct.pack('<I',len(f)))
        for a,b,c in f:
            o.write(struct.pack('<3f',0,0,0))
            for i in (a,b,c): o.write(struct.pack('<3f',*(x*scale for x in v[i])))
            o.write(b'\0\0')
if len(sys.argv) != 4:
    sys.exit(__doc__)
kind=sys.argv[1]; n=int(sys.argv[2]); out=sys.argv[3]
if kind=='ico': v,f=icosphere(n)
elif kind=="uv":
    nu=int(math.sqrt(n/2)*1.4); nv=max(3,int(n/(2*nu)))
    v,f=uv(nu,nv)
else:
    nu=int(math.sqrt(n/2)*1.4); nv=max(3,int(n/(2*nu)))
    v,f=uv(nu,nv,noise=0.004,axes=(1.0,0.7,0.45))
write_stl(out,v,f); print(out,len(v),len(f))
