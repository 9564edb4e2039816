"""Translation skinning (DESIGN §2): v' = v + Σ_k w_k (j_k − j_k,neutral), ≤ 4 influences."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

MAX_INFLUENCES = 4


@dataclass(frozen=True, eq=False)
class SkinWeights:
    """Sparse skin weights: ``indices`` (V, 4) int32 joint indices and ``weights`` (V, 4)
    float32, each row summing to at most 1 (the rest of a vertex stays with the unmoving head;
    an unweighted vertex never moves)."""

    indices: np.ndarray
    weights: np.ndarray
    joint_count: int

    def __post_init__(self) -> None:
        idx = np.ascontiguousarray(self.indices, dtype=np.int32)
        w = np.ascontiguousarray(self.weights, dtype=np.float32)
        if idx.shape != w.shape or idx.ndim != 2 or idx.shape[1] != MAX_INFLUENCES:
            raise ValueError(f"skin weights need (V, 4) indices and weights, got {idx.shape}")
        if len(idx) and (idx.min() < 0 or idx.max() >= self.joint_count):
            raise ValueError(f"skin weight joint index out of range 0..{self.joint_count - 1}")
        if not np.all(np.isfinite(w)) or (w < 0).any():
            raise ValueError("skin weights must be finite and non-negative")
        object.__setattr__(self, "indices", idx)
        object.__setattr__(self, "weights", w)
        rows = np.repeat(np.arange(len(idx)), MAX_INFLUENCES)
        matrix = scipy.sparse.csr_matrix(
            (w.ravel().astype(np.float64), (rows, idx.ravel())), shape=(len(idx), self.joint_count)
        )
        matrix.sum_duplicates()
        matrix.eliminate_zeros()
        object.__setattr__(self, "matrix", matrix)

    @classmethod
    def from_dense(cls, dense: np.ndarray) -> SkinWeights:
        """Keep the 4 largest weights of each row of a dense (V, J) matrix and renormalize."""
        dense = np.asarray(dense, dtype=np.float64)
        v, j = dense.shape
        k = min(MAX_INFLUENCES, j)
        top = np.argsort(-dense, axis=1)[:, :k]
        w = np.take_along_axis(dense, top, axis=1)
        total = w.sum(axis=1, keepdims=True)
        w = np.divide(w, total, out=np.zeros_like(w), where=total > 0)
        idx = np.zeros((v, MAX_INFLUENCES), np.int32)
        wt = np.zeros((v, MAX_INFLUENCES), np.float32)
        idx[:, :k], wt[:, :k] = top, w
        return cls(idx, wt, j)


def skin(vertices: np.ndarray, weights: SkinWeights, offsets: np.ndarray) -> np.ndarray:
    """Skinned vertices (V, 3): ``vertices`` (V, 3) plus the weighted joint ``offsets`` (J, 3)
    (posed minus neutral joint positions)."""
    return vertices + weights.matrix @ np.asarray(offsets, dtype=np.float64)


def skin_dense(vertices: np.ndarray, weights: SkinWeights, offsets: np.ndarray) -> np.ndarray:
    """The same sum written out per influence: the reference the sparse and GPU paths match."""
    gathered = np.asarray(offsets, np.float64)[weights.indices]  # (V, 4, 3)
    return vertices + np.einsum("vk,vkc->vc", weights.weights.astype(np.float64), gathered)
