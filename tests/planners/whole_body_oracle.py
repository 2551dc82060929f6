"""The brute-force optimum of a whole-body plan, the oracle of test_whole_body.py.

The product graph is enumerated explicitly: every configuration (one stop per section),
every move of one section to a workspace neighbour, each move checked at every
intermediate motor step; then scipy's Dijkstra on it. The check of the moves is compiled
(numba), written apart from the code under test: it composes the sections' frames and
measures the distances to the obstacles itself, and it neither bounds nor bisects (the
planner's ``move_free`` does both). What it shares with the planner are the primitives
tested on their own in tests/geometry: the sections' local poses at the stops (``Body``'s
samples, tips and rotations), a section's pose part way through a move
(``body.arc_pose``, ``body.rod_pose``) and the clearance of a configuration at its stops
(``Body.clearance_of_indices``).

Compiled without numba's on-disk cache (it would be written next to this file, into the
checkout): it compiles once per test session, in about a second.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.sparse.csgraph import dijkstra

from crplan.geometry.body import ARC, Body, arc_pose, rod_pose


@njit(nogil=True)
def _distance(x, y, z, spheres, boxes, cylinders):
    """Distance (mm) of a point to the nearest obstacle surface (0 inside): spheres
    (centre, radius), axis-aligned boxes (min, max), capped cylinders (base, unit axis,
    radius, height)."""
    best = np.inf
    for k in range(spheres.shape[0]):
        d = math.sqrt((x - spheres[k, 0]) ** 2 + (y - spheres[k, 1]) ** 2
                      + (z - spheres[k, 2]) ** 2) - spheres[k, 3]
        best = min(best, max(d, 0.0))
    for k in range(boxes.shape[0]):
        dx = max(boxes[k, 0] - x, x - boxes[k, 3], 0.0)
        dy = max(boxes[k, 1] - y, y - boxes[k, 4], 0.0)
        dz = max(boxes[k, 2] - z, z - boxes[k, 5], 0.0)
        best = min(best, math.sqrt(dx * dx + dy * dy + dz * dz))
    for k in range(cylinders.shape[0]):
        rx, ry, rz = x - cylinders[k, 0], y - cylinders[k, 1], z - cylinders[k, 2]
        t = rx * cylinders[k, 3] + ry * cylinders[k, 4] + rz * cylinders[k, 5]
        qx = rx - t * cylinders[k, 3]
        qy = ry - t * cylinders[k, 4]
        qz = rz - t * cylinders[k, 5]
        dr = max(math.sqrt(qx * qx + qy * qy + qz * qz) - cylinders[k, 6], 0.0)
        dt = max(-t, t - cylinders[k, 7], 0.0)
        best = min(best, math.sqrt(dr * dr + dt * dt))
    return best


@njit(nogil=True)
def _collides(frame, base, samples, scene):
    """Whether a section's local ``samples`` placed by ``(frame, base)`` come nearer an
    obstacle than the body radius."""
    spheres, boxes, cylinders, radius = scene
    for j in range(samples.shape[0]):
        x, y, z = samples[j, 0], samples[j, 1], samples[j, 2]
        wx = base[0] + frame[0, 0] * x + frame[0, 1] * y + frame[0, 2] * z
        wy = base[1] + frame[1, 0] * x + frame[1, 1] * y + frame[1, 2] * z
        wz = base[2] + frame[2, 0] * x + frame[2, 1] * y + frame[2, 2] * z
        if _distance(wx, wy, wz, spheres, boxes, cylinders) - radius < 0.0:
            return True
    return False


@njit(nogil=True)
def _carry(frame, base, tip, rotation):
    """The frame ``(rotation, origin)`` at the tip of a section placed by ``(frame,
    base)`` whose local tip and tip rotation are given (loops: numba's ``@`` on 3 x 3
    arrays calls BLAS)."""
    new_frame = np.empty((3, 3))
    new_base = np.empty(3)
    for r in range(3):
        new_base[r] = base[r] + frame[r, 0] * tip[0] + frame[r, 1] * tip[1] \
            + frame[r, 2] * tip[2]
        for c in range(3):
            new_frame[r, c] = frame[r, 0] * rotation[0, c] + frame[r, 1] * rotation[1, c] \
                + frame[r, 2] * rotation[2, c]
    return new_frame, new_base


@njit(nogil=True)
def _moves_free(config, section, move, stops, step_poses, scene):
    """Whether the move ``move`` (a directed workspace edge) of ``section`` from the
    configuration ``config`` is free at every intermediate motor step."""
    samples, tips, rotations = stops
    step_samples, step_tips, step_rotations = step_poses
    frame = np.eye(3)
    base = np.zeros(3)
    for k in range(section):
        i = config[k]
        frame, base = _carry(frame, base, tips[i], rotations[i])
    for step in range(step_samples.shape[1]):
        if _collides(frame, base, step_samples[move, step], scene):
            return False
        f, b = _carry(frame, base, step_tips[move, step], step_rotations[move, step])
        for k in range(section + 1, config.shape[0]):
            i = config[k]
            if _collides(f, b, samples[i], scene):
                return False
            f, b = _carry(f, b, tips[i], rotations[i])
    return True


@njit(nogil=True)
def _free_moves(n_sections, n, free, move_from, move_to, degree, stops, step_poses, scene):
    """Every free move between free configurations, rows (from, to, section, directed
    move) (``degree``: the most neighbours a stop has); configurations are numbered as
    ``itertools.product(range(n), repeat=n_sections)`` lists them (section 0 the most
    significant digit)."""
    n_states = free.shape[0]
    out = np.empty((n_states * n_sections * degree, 4), dtype=np.int64)
    count = 0
    config = np.empty(n_sections, dtype=np.int64)
    for code in range(n_states):
        if not free[code]:
            continue
        rest = code
        for k in range(n_sections - 1, -1, -1):
            config[k] = rest % n
            rest //= n
        for k in range(n_sections):
            weight = n ** (n_sections - 1 - k)
            for move in range(move_from.shape[0]):
                if move_from[move] != config[k]:
                    continue
                target = code + (move_to[move] - config[k]) * weight
                if not free[target]:
                    continue
                if _moves_free(config, k, move, stops, step_poses, scene):
                    out[count, 0], out[count, 1] = code, target
                    out[count, 2], out[count, 3] = k, move
                    count += 1
    return out[:count]


def _step_poses(body: Body, move_from: np.ndarray, move_to: np.ndarray):
    """Each directed move's local section pose at every intermediate motor step (1 ..
    m - 1): samples (M, m - 1, n, 3), tips (M, m - 1, 3), rotations (M, m - 1, 3, 3)."""
    m = body.env.section.steps_per_move
    shape = (len(move_from), max(m - 1, 0))
    samples = np.empty(shape + (body.n_samples, 3))
    tips = np.empty(shape + (3,))
    rotations = np.empty(shape + (3, 3))
    motor_range = body.env.section.motor_range
    for j, (a, b) in enumerate(zip(move_from, move_to)):
        for step in range(1, m):
            t = step / m
            out = samples[j, step - 1], tips[j, step - 1], rotations[j, step - 1]
            if body.model == ARC:
                sa, sb = body.stop_steps[a], body.stop_steps[b]
                arc_pose(sa[0] + t * (sb[0] - sa[0]), sa[1] + t * (sb[1] - sa[1]),
                         body.length, motor_range, *out)
            else:
                rod_pose(body.tips[a], body.tips[b], t, *out)
    return samples, tips, rotations


@dataclass
class ProductGraph:
    """The free configurations of a body and its free moves (weights apart)."""

    n_states: int
    free: np.ndarray  # (n_states,) bool
    end_tips: np.ndarray  # (n_states, 3): the robot's end tip in each configuration
    moves: np.ndarray  # (n_moves, 4): from, to, section, directed move
    edge_ids: np.ndarray  # (n_moves,): the workspace edge of each move


_GRAPHS: weakref.WeakKeyDictionary[Body, ProductGraph] = weakref.WeakKeyDictionary()


def product_graph(body: Body) -> ProductGraph:
    """The product graph of ``body`` (kept while the body lives: tests plan several
    queries on one body)."""
    if body in _GRAPHS:
        return _GRAPHS[body]
    env, n, n_sections = body.env, body.env.n_points, body.n_sections
    indptr, neighbours, eids = env.adjacency
    move_from = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    move_to = np.asarray(neighbours, dtype=np.int64)
    states = np.array(np.unravel_index(np.arange(n ** n_sections), (n,) * n_sections)).T
    free = np.array([body.clearance_of_indices(list(s)) >= 0 for s in states])
    end_tips = np.array([body.backbone_of_indices(list(s))[-1] for s in states])
    scene = (*body.scene.arrays, float(body.scene.body_radius))
    moves = _free_moves(n_sections, n, free, move_from, move_to, int(np.diff(indptr).max()),
                        (body.samples, body.tips, body.rotations),
                        _step_poses(body, move_from, move_to), scene)
    graph = ProductGraph(n ** n_sections, free, end_tips, moves,
                         np.asarray(eids, dtype=np.int64)[moves[:, 3]])
    _GRAPHS[body] = graph
    return graph


def brute_force(body, weights, start, goal=None, goal_point=None):
    """The optimal F from configuration ``start`` to the configuration ``goal`` or to
    ``goal_point`` (then F adds the accuracy term at the end), ``inf`` where none is
    reachable: Dijkstra on :func:`product_graph` with each move's cost ``w_dist`` x the
    end tip's travel + ``w_motor`` x the move's motor steps + ``w_mech``."""
    g = product_graph(body)
    n, n_sections = body.env.n_points, body.n_sections
    w_dist, w_mot, w_mech, w_acc = weights
    rows, cols = g.moves[:, 0], g.moves[:, 1]
    cost = (w_dist * np.linalg.norm(g.end_tips[cols] - g.end_tips[rows], axis=1)
            + w_mot * body.env.edge_steps[g.edge_ids] + w_mech * 1.0)
    graph = sp.csr_matrix((cost, (rows, cols)), shape=(g.n_states, g.n_states))
    code = int(np.ravel_multi_index(tuple(start), (n,) * n_sections))
    dist = dijkstra(graph, indices=code)
    if goal is not None:
        return dist[np.ravel_multi_index(tuple(goal), (n,) * n_sections)]
    ends = dist + w_acc * np.linalg.norm(g.end_tips - np.asarray(goal_point), axis=1)
    return ends[g.free].min()
