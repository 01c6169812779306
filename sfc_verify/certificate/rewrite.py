"""Exact rewrites of a CasADi SX graph that remove interval dependency.

The controller sees e = q_d(t) - q; the proof writes q = q_d(t) - q~, so the graph holds
q_d(t) - (q_d(t) - q~). In real arithmetic that is q~, but an interval evaluation widens it by twice
the range of q_d(t) over the box's t interval (for joint 1 of the paper's arm, 2.6 rad/s x the
t width). :func:`cancel_differences` replaces every a - (a - b) by b (an identity of real
numbers, so enclosures of the rewritten graph enclose the original function's values); common
subexpressions are merged first (:func:`casadi.cse`) so that both a's are the same node.
"""

from __future__ import annotations

import casadi as ca


def _leaf(s: ca.SX) -> bool:
    return bool(s.is_symbolic() or s.is_constant() or s.n_dep() == 0)


def _rebuild(root: ca.SX, memo: dict[int, ca.SX]) -> ca.SX:
    """The rewritten scalar node ``root`` (iterative post-order; ``memo`` by element hash)."""
    stack = [root]
    while stack:
        s = stack[-1]
        h = s.element_hash()
        if h in memo:
            stack.pop()
            continue
        if _leaf(s):
            memo[h] = s
            stack.pop()
            continue
        deps = [s.dep(k) for k in range(s.n_dep())]
        todo = [d for d in deps if d.element_hash() not in memo]
        if todo:
            stack.extend(todo)
            continue
        stack.pop()
        new = [memo[d.element_hash()] for d in deps]
        op = s.op()
        if op == ca.OP_SUB:
            a, c = new
            if not _leaf(c) and c.op() == ca.OP_SUB and c.dep(0).element_hash() == a.element_hash():
                memo[h] = c.dep(1)  # a - (a - b) = b
                continue
        memo[h] = ca.SX.unary(op, new[0]) if len(new) == 1 else ca.SX.binary(op, new[0], new[1])
    return memo[root.element_hash()]


def cancel_differences(expr: ca.SX) -> ca.SX:
    """``expr`` (dense column) with every a - (a - b) replaced by b, after merging common
    subexpressions; the same real function of the same symbols."""
    merged = ca.cse(expr)
    memo: dict[int, ca.SX] = {}
    return ca.vertcat(*[_rebuild(merged[k], memo) for k in range(merged.numel())])
