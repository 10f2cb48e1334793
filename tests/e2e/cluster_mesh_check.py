"""A free-surface include's mesh2 is closed and manifold: every edge of its faces belongs to exactly two
faces, used once in each direction (consistently oriented), and every face index names a vertex.
  cluster_mesh_check.py FreeSurface_<frame>.inc"""
import re
import sys
from collections import Counter


def main():
    text = open(sys.argv[1]).read()
    verts = re.search(r"vertex_vectors\s*\{\s*(\d+)", text)
    faces = re.search(r"face_indices\s*\{\s*(\d+),(.*?)\}", text, re.S)
    if not verts or not faces:
        print("no mesh2 with vertices and faces in", sys.argv[1])
        return 1
    nv = int(verts.group(1))
    tris = [tuple(int(i) for i in m) for m in re.findall(r"<(\d+),(\d+),(\d+)>", faces.group(2))]
    if len(tris) != int(faces.group(1)) or not tris:
        print(f"{len(tris)} faces listed, the count says {faces.group(1)}")
        return 1
    directed = Counter()
    for a, b, c in tris:
        if max(a, b, c) >= nv:
            print(f"face <{a},{b},{c}> names a vertex beyond the {nv}")
            return 1
        for e in ((a, b), (b, c), (c, a)):
            directed[e] += 1
    undirected = Counter()
    for (a, b), n in directed.items():
        undirected[(min(a, b), max(a, b))] += n
    boundary = sum(1 for n in undirected.values() if n == 1)
    non_manifold = sum(1 for n in undirected.values() if n > 2)
    flipped = sum(1 for (a, b), n in directed.items() if n > 1 or (b, a) not in directed)
    print(f"{nv} vertices, {len(tris)} faces: {boundary} boundary edges, {non_manifold} non-manifold edges, "
          f"{flipped} edges not used once each way")
    return 0 if boundary == 0 and non_manifold == 0 and flipped == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
