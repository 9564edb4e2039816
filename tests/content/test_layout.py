from itertools import combinations

from content import layout as L


def test_no_two_canvases_overlap():
    # a finger inside one canvas must never be claimed by another region
    for (a, ra), (b, rb) in combinations(L.CANVASES.items(), 2):
        overlap_x = min(ra.x1, rb.x1) - max(ra.x0, rb.x0)
        overlap_y = min(ra.y1, rb.y1) - max(ra.y0, rb.y0)
        assert overlap_x <= 0 or overlap_y <= 0, f"{a} and {b} overlap"


def test_canvases_lie_inside_the_panel():
    for name, r in L.CANVASES.items():
        assert 0 <= r.x0 < r.x1 <= 1 and 0 <= r.y0 < r.y1 <= 1, name
