"""Visibility graphs' shortest paths: Dijkstra, the tie rule, the node pairs in blocks.

Shared by the robots' paths (`cotransport.routing.disc`), the formation's route
(`cotransport.routing.region`) and the world generator's solvability route
(`cotransport.worldgen.cspace`). Sec. II-A: each robot's motion is planned in real time,
so the graphs are built and searched vectorised.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

#: First window: this far (m) beyond start and goal, plus this share of their distance.
WINDOW_MARGIN = 1.0
WINDOW_SHARE = 0.05
#: Relative slack of the window and bound tests (float sums of lengths: ~1e-15).
WINDOW_TOL = 1e-9

#: How many node pairs of a visibility graph are tested at once (`pair_blocks`).
PAIRS_PER_BLOCK = 1 << 20


def pair_blocks(n: int, size: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """`np.triu_indices(n, k=1)` in its order, a run of whole rows at a time of at most
    `size` pairs (one row at least)."""
    rows = np.arange(n - 1)
    ends = np.cumsum(n - 1 - rows)  # pairs up to and including each row
    r0, done = 0, 0
    while r0 < n - 1:
        r1 = max(int(np.searchsorted(ends, done + size, side="right")), r0 + 1)
        counts = n - 1 - rows[r0:r1]
        ii = np.repeat(rows[r0:r1], counts)
        # row i's partners i+1 .. n-1: a running index less each row's start
        starts = np.cumsum(counts) - counts
        jj = np.arange(int(counts.sum())) - np.repeat(starts, counts) + ii + 1
        yield ii, jj
        done, r0 = int(ends[r1 - 1]), r1


def graph_path(xy: np.ndarray, free: np.ndarray, ii: np.ndarray, jj: np.ndarray
               ) -> list[int] | None:
    """Node indices of the shortest path from node 0 to node 1 of a visibility graph:
    nodes `xy` (n, 2), candidate edges (ii, jj) of which `free` are usable, weighted by
    length (scipy's Dijkstra on the sparse graph). None when node 1 is not reachable."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n = len(xy)
    length = np.hypot(*(xy[ii] - xy[jj]).T)
    graph = csr_matrix((length[free], (ii[free], jj[free])), shape=(n, n))
    # (scipy's stubs take `indices` as an array only; one index gives 1-D answers.)
    dist, pred = dijkstra(graph, directed=False, indices=0,  # type: ignore[call-overload]
                          return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    out = [1]
    while out[-1] != 0:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def tie_path(xy: np.ndarray, ii: np.ndarray, jj: np.ndarray
              ) -> tuple[list[int], float] | None:
    """Like `graph_path` (scipy's Dijkstra) over the edges (ii, jj), every one usable, but
    among equally short paths the one with
    the fewest legs, then the lowest node indices: a choice made from the distances of
    the nodes on shortest paths alone, where scipy's predecessor depends on its heap's
    order over every node (the window's argument needs the former). Returns the node
    indices and the length, None when node 1 is not reachable."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n = len(xy)
    a, b, w = ii, jj, np.hypot(*(xy[ii] - xy[jj]).T)
    graph = csr_matrix((np.concatenate([w, w]), (np.concatenate([a, b]),
                                                 np.concatenate([b, a]))), shape=(n, n))
    # (scipy's stubs take `indices` as an array only; one index gives 1-D answers.)
    dist, pred = dijkstra(graph, directed=True, indices=0,  # type: ignore[call-overload]
                          return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    # Breadth first from the goal over the tight edges (dist[r] + |r q| == dist[q]).
    indptr, indices, data = graph.indptr, graph.indices, graph.data
    parent = {1: -1}
    frontier = [1]
    while 0 not in parent:
        nxt: list[int] = []
        for q in frontier:
            row = slice(indptr[q], indptr[q + 1])
            nbr = indices[row]
            tight = nbr[(dist[nbr] + data[row] == dist[q]) & (nbr != q)]
            for r in np.sort(tight).tolist():
                if r not in parent:
                    parent[r] = q
                    nxt.append(r)
        if not nxt:  # cannot happen (each reached node has a tight predecessor): scipy's
            out = [1]
            while out[-1] != 0:
                out.append(int(pred[out[-1]]))
            return out[::-1], float(dist[1])
        frontier = nxt
    out = [0]
    while out[-1] != 1:
        out.append(parent[out[-1]])
    return out, float(dist[1])
