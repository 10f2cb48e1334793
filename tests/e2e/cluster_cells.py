"""Two CellField includes of one frame select the same cells: the header's count of selected cells is the
same, the boxes of the second cover every cell the first's cover, and the second covers no cell beyond
the selected ones (its boxes may be cut differently, and may draw enclosed cells the first left out).
  cluster_cells.py CellField_A.inc CellField_B.inc"""
import re
import sys


def read(path):
    text = open(path).read()
    head = re.findall(r"// CellField \S+ flag (\d+) .*?: (\d+) cells as (\d+) boxes", text)
    cells = set()
    for box in re.findall(r"box\{<([-\d.e]+),([-\d.e]+),([-\d.e]+)>,<([-\d.e]+),([-\d.e]+),([-\d.e]+)>\}", text):
        lo = [int(round(float(v))) for v in box[:3]]
        hi = [int(round(float(v))) for v in box[3:]]
        for x in range(lo[0], hi[0]):
            for y in range(lo[1], hi[1]):
                for z in range(lo[2], hi[2]):
                    cells.add((x, y, z))
    return head, cells


def main():
    (ha, a), (hb, b) = read(sys.argv[1]), read(sys.argv[2])
    selected_a = sum(int(h[1]) for h in ha)
    selected_b = sum(int(h[1]) for h in hb)
    boxes_a = sum(int(h[2]) for h in ha)
    boxes_b = sum(int(h[2]) for h in hb)
    ok = selected_a == selected_b and a <= b and len(b) <= selected_b
    print(f"{sys.argv[2]}: {selected_b} cells selected ({selected_a} in the first), {boxes_b} boxes "
          f"({boxes_a}), {len(b - a)} enclosed cells drawn beyond the first's" + ("" if ok else ": DIFFERENT"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
