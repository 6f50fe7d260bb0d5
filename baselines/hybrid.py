"""Hybrid odometry: the network proposes, a small exact correlative search decides.

Steps, per pair of scans:

1. the network (any ``gridodom.odometer.NetworkEstimator``, batched) gives a
   relative pose ``T_net`` and a covariance ``Sigma_net``;
2. a search window is sized from ``Sigma_net``: ``+- k sigma`` in x / y and in
   heading, clipped to ``[min, max]`` (a few cells and a few degrees), and
   centred on ``T_net`` snapped to the full search's lattice (cells of the
   resolution, heading steps of the same auto step); its headings are every
   ``angular_step_factor``-th heading of that lattice (default 2), so its
   candidates are a subset of the full-window CSM's;
3. that window is searched exhaustively (a few thousand candidates: cheaper
   than building branch and bound's max-pooled levels) and the best pose is
   refined sub-cell like the full CSM's (``baselines.csm``). With every
   heading of the full lattice the poses are the full CSM's wherever its
   optimum lies inside the window (a best on its border moves it: step 4);
   every 2nd heading halves the headings' cost, but then the answer depends
   on which half: a proposal a fraction of a step off in heading swaps the
   half, so the answers move with the network's pass count. With every
   heading they hardly do (results/cost), so the 10 Hz preset (``stream``)
   runs one pass and every heading;
4. when the best candidate lies on the border of that window, the true
   optimum may lie outside it (the network was further off than its
   covariance said, e.g. on real data it never saw): a window of the same
   size is searched around that best, up to ``max_walks`` times (on real logs
   most pairs that would go to the full window need one or two such moves,
   each a fraction of the full window's cost, with the same poses); a best still on the
   border re-matches with the full CSM window (``escalate``); likewise when the
   best mean
   likelihood is far below that of the sequence's recent pairs
   (``escalate_score_factor`` of their running median): the window then holds
   only a poor local optimum (on freiburg-079 the hybrid's two worst steps were
   such pairs); and, with
   ``escalate_short_factor`` (keyframe logs), when the step is shorter than that
   factor x the median of the sequence's recent steps in translation and in
   heading alike: a keyframe log stores a scan only after a metre or some tens
   of degrees, and along a corridor the network and the small window both
   settle on the corridor's alias near zero motion (results/hybrid-short-steps);
5. when the matcher fails (too few points, no overlap) the network's
   estimate and covariance are kept, so a step is only lost if both fail;
6. with ``arbitrate_window_m`` and a ``fallback`` (off by default), where the
   network's covariance opens the window to at least that many metres, the
   fallback matches the pair too and the answer the scans agree with more
   stays (``gridodom.agreement.scan_agreement``): an unsure proposal is where
   the small window's sharp field can settle on a corridor's alias.

With a ``fallback`` matcher (a ``PairEstimator``; on keyframe logs the
coarse-to-fine wide CSM) the escalated pairs, and those whose small window
failed, go to it instead of the full window around zero motion, which cannot
reach a keyframe step of a metre or more. With ``fallback_turn_deg`` the wide
matches of short steps and unsure proposals search only the headings within
that of the answer so far at first (over the wide window's whole translation;
the whole window where that best lies on their heading border): there the
small window's heading is right and the step aliases along a corridor.

The window is much smaller than the full-window CSM's, so the exact search is
many times cheaper, while the final pose is the matcher's (sub-cell accurate).
With ``pipeline`` the network estimates the next chunk of pairs on a second
thread while this chunk is matched (torch and the numba kernels release the
GIL): on two cores the network's time then hides behind the matching's; the
CPU time per pair is unchanged.
"""

from __future__ import annotations

import dataclasses
import statistics
from collections import deque
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from baselines.csm.config import CSMConfig, MatcherConfig
from baselines.csm.matcher import lattice_step, match_points, on_border, scan_points
from baselines.csm.odometry import CoarseToFineCSM
from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.config import load_config
from gridodom.evaluation import Estimates
from gridodom.odometer import NetworkEstimator
from gridodom.scan import Scan, Sequence
from gridodom.search import SEARCH_FIELDS, SearchOptions

__all__ = ["HybridOdometry", "hybrid_from_checkpoint", "on_border"]


class HybridOdometry:
    """``PairEstimator``: network estimate + covariance centre a small exact CSM window."""

    def __init__(self, network, matcher: MatcherConfig | None = None, sigmas: float = 4.0,
                 min_window_m: float = 0.06, max_window_m: float = 0.3,
                 min_window_deg: float = 1.5, max_window_deg: float = 8.0, name: str = "hybrid",
                 escalate: bool = True, small_method: str = "exhaustive",
                 escalate_score_factor: float = 0.6, score_history: int = 50, max_walks: int = 2,
                 pipeline: bool = True, chunk: int = 64, angular_step_factor: int = 2, fallback=None,
                 escalate_short_factor: float = 0.0, arbitrate_window_m: float = 0.0, fallback_turn_deg: float = 0.0):
        if not (sigmas > 0 and 0 < min_window_m <= max_window_m and 0 < min_window_deg <= max_window_deg):
            raise ValueError("HybridOdometry: need sigmas > 0 and 0 < min <= max for both windows")
        self.network = network
        self.matcher = matcher or MatcherConfig()
        self.sigmas = float(sigmas)
        self.min_window_m, self.max_window_m = float(min_window_m), float(max_window_m)
        self.min_window_deg, self.max_window_deg = float(min_window_deg), float(max_window_deg)
        self.name = name
        self.num_parameters = getattr(network, "num_parameters", None)
        if small_method not in ("exhaustive", "bnb"):
            raise ValueError(f"HybridOdometry: small_method must be exhaustive or bnb, got {small_method!r}")
        self.small_method = small_method
        self.escalate = bool(escalate)
        if not (0 <= escalate_score_factor < 1 and score_history >= 1):
            raise ValueError("HybridOdometry: need 0 <= escalate_score_factor < 1 and score_history >= 1")
        self.escalate_score_factor = float(escalate_score_factor)
        self._scores: deque = deque(maxlen=int(score_history))  # recent accepted small-window scores
        if not 0 <= escalate_short_factor < 1:
            raise ValueError(f"HybridOdometry: escalate_short_factor must be in [0, 1), got {escalate_short_factor}")
        self.escalate_short_factor = float(escalate_short_factor)
        if not (np.isfinite(arbitrate_window_m) and arbitrate_window_m >= 0):
            raise ValueError(f"HybridOdometry: arbitrate_window_m must be finite and >= 0, got {arbitrate_window_m}")
        if arbitrate_window_m and fallback is None:
            raise ValueError("HybridOdometry: arbitrate_window_m needs a fallback matcher to ask")
        self.arbitrate_window_m = float(arbitrate_window_m)
        if not (np.isfinite(fallback_turn_deg) and fallback_turn_deg >= 0):
            raise ValueError(f"HybridOdometry: fallback_turn_deg must be finite and >= 0, got {fallback_turn_deg}")
        if fallback_turn_deg and not isinstance(fallback, CoarseToFineCSM):
            raise ValueError("HybridOdometry: fallback_turn_deg narrows a coarse-to-fine fallback's coarse search; "
                             f"the fallback is {type(fallback).__name__}")
        # a short step's or an unsure proposal's wide match: the coarse stage first searches the headings within
        # this of the answer so far (CoarseToFineCSM.basin): those proposals alias a corridor's length, not its turn
        self.fallback_turn_deg = float(fallback_turn_deg)
        self._steps: deque = deque(maxlen=int(score_history))  # recent estimated steps: (metres, radians)
        self._sequence = None  # the sequence the scores belong to
        if max_walks < 0:
            raise ValueError(f"HybridOdometry: max_walks must be >= 0, got {max_walks}")
        self.max_walks = int(max_walks)
        if chunk < 1:
            raise ValueError(f"HybridOdometry: chunk must be >= 1, got {chunk}")
        self.pipeline, self.chunk = bool(pipeline), int(chunk)  # network ahead on a thread, by chunks
        if angular_step_factor < 1 or int(angular_step_factor) != angular_step_factor:
            raise ValueError(f"HybridOdometry: angular_step_factor must be a whole number >= 1, "
                             f"got {angular_step_factor}")
        self.angular_step_factor = int(angular_step_factor)  # small windows: every n-th full-lattice heading
        # escalations: the full CSM window of ``matcher`` around zero motion, or this PairEstimator (e.g. the
        # coarse-to-fine wide matcher on keyframe logs, whose steps lie far outside the 10 Hz window)
        self.fallback = fallback
        # the small window's search: a few thousand candidates, where the exhaustive kernel beats branch
        # and bound's max-pooled levels (building them costs more than scoring every candidate)
        self._small = dataclasses.replace(self.matcher, method=self.small_method)
        self.reset_counts()
        # counters: pairs; fallbacks (the matcher failed, the network's estimate kept); walks (small
        # windows moved onto a border best) over walked_pairs; escalations (matched again with the full
        # window), of which score_escalations for a poor score

    def window(self, cov: np.ndarray) -> tuple[float, float]:
        """(linear_window_m, angular_window_deg) for a network covariance (3, 3)."""
        lin, ang = self.windows(np.asarray(cov, np.float64).reshape(1, 3, 3))
        return float(lin[0]), float(ang[0])

    def windows(self, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``window`` of each covariance (M, 3, 3): (M,) metres and (M,) degrees."""
        cov = np.asarray(cov, np.float64)
        finite = np.all(np.isfinite(cov), axis=(1, 2))
        c = np.where(finite[:, None, None], cov, 0.0)
        # the window is axis-aligned: bound it by the largest positional standard deviation (the
        # larger eigenvalue of the symmetrised 2 x 2 block, in closed form)
        a, d, b = c[:, 0, 0], c[:, 1, 1], 0.5 * (c[:, 0, 1] + c[:, 1, 0])
        top = 0.5 * (a + d) + np.sqrt((0.5 * (a - d)) ** 2 + b * b)
        sxy = np.sqrt(np.maximum(top, 0.0))
        sth = np.degrees(np.sqrt(np.maximum(c[:, 2, 2], 0.0)))
        lin = np.clip(self.sigmas * sxy, self.min_window_m, self.max_window_m)
        ang = np.clip(self.sigmas * sth, self.min_window_deg, self.max_window_deg)
        return np.where(finite, lin, self.max_window_m), np.where(finite, ang, self.max_window_deg)

    def snap(self, init: np.ndarray, query) -> np.ndarray:
        """``init`` rounded to the full search's lattice (zero-motion centred) for this query scan.

        ``query``: a Scan, or points already through ``scan_points(..., query=True)``.
        """
        cfg = self.matcher
        q = scan_points(query, cfg, query=True) if isinstance(query, Scan) else query
        return self._snap(init, lattice_step(q, cfg))

    def _snap(self, init: np.ndarray, step: float) -> np.ndarray:
        res = self.matcher.resolution_m
        return np.array([np.round(init[0] / res) * res, np.round(init[1] / res) * res,
                         np.round(init[2] / step) * step])

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        if seq.name != self._sequence:
            self._sequence = seq.name
            self._scores.clear()
            self._steps.clear()
        points = _PreparedScans(seq, self.matcher)  # consecutive pairs share scans: each is prepared once
        if not self.pipeline or len(prev) <= self.chunk:
            return self._refine(self.network.estimate(seq, prev, cur), prev, cur, points)
        # the network's next chunk runs on another thread while this one is matched: torch and the
        # numba kernels release the GIL, so the two overlap on a multi-core machine (same results)
        parts = [slice(s, s + self.chunk) for s in range(0, len(prev), self.chunk)]
        out = []
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="hybrid-network") as pool:
            ahead = pool.submit(self.network.estimate, seq, prev[parts[0]], cur[parts[0]])
            for n, part in enumerate(parts):
                net = ahead.result()
                if n + 1 < len(parts):
                    ahead = pool.submit(self.network.estimate, seq, prev[parts[n + 1]], cur[parts[n + 1]])
                out.append(self._refine(net, prev[part], cur[part], points))
        return Estimates(np.concatenate([e.poses for e in out]), np.concatenate([e.cov for e in out]),
                         np.concatenate([e.ok for e in out]))

    def _refine(self, net: Estimates, prev: np.ndarray, cur: np.ndarray, points) -> Estimates:
        """The network's estimates of pairs (prev, cur) matched in their small windows."""
        poses = net.poses.copy()
        cov = net.cov.copy() if net.cov is not None else np.full((len(prev), 3, 3), np.nan)
        ok = net.ok.copy()
        lins, angs = self.windows(cov)
        for n, (i, j) in enumerate(zip(prev, cur)):
            ref, qry = points.reference(int(i)), points.query(int(j))
            init = net.poses[n] if net.ok[n] else np.zeros(3)
            step = lattice_step(qry, self.matcher)  # the full search's heading step
            size = (lins[n], angs[n], float(np.degrees(self.angular_step_factor * step)))
            m = match_points(ref, qry, self._snap(init, step), self._small, size)
            self.pairs += 1
            walks = 0
            border = m.ok and on_border(m)
            while self.escalate and border and walks < self.max_walks:
                # the best lies on the window's face: search a window of the same size around it
                m = match_points(ref, qry, m.lattice_pose, self._small, size)
                border = m.ok and on_border(m)
                walks += 1
            self.walks += walks
            self.walked_pairs += walks > 0
            # escalate: a best on the border or a poor score; with a fallback also a failed small window
            short = m.ok and not border and self._short(m.pose)
            escalate = (border or self._poor(m.score) or short) if m.ok else self.fallback is not None
            asked = False  # the fallback has matched this pair already
            if self.escalate and escalate:
                self.escalations += 1
                self.score_escalations += m.ok and not border and not short
                self.short_escalations += short
                if self.fallback is not None:
                    wide = self._ask_fallback(points.seq, int(i), int(j), m.pose if m.ok else init, near=short)
                    asked = True
                    if wide.ok[0]:
                        poses[n], cov[n], ok[n] = wide.poses[0], wide.cov[0], True
                        self._steps.append(_step_size(wide.poses[0]))
                        continue
                # the full CSM window, around zero motion (its search seeded with the small window's answer)
                m = match_points(ref, qry, None, self.matcher, seed=m.lattice_pose if m.ok else None)
            elif m.ok:
                self._scores.append(m.score)
            if m.ok:
                poses[n], cov[n], ok[n] = m.pose, m.covariance, True
            else:
                self.fallbacks += 1
            took = bool(self.arbitrate_window_m) and not asked and lins[n] >= self.arbitrate_window_m and \
                self._arbitrate(points.seq, int(i), int(j), n, poses, cov, ok)
            if m.ok or took:
                self._steps.append(_step_size(poses[n]))
        return Estimates(poses, cov, ok)

    def _arbitrate(self, seq: Sequence, i: int, j: int, n: int, poses, cov, ok) -> bool:
        """Pair (i, j), row ``n``: the fallback's answer replaces the row's where the scans agree with it more
        (or where the row has none); returns whether it did."""
        self.arbitrations += 1
        wide = self._ask_fallback(seq, i, j, poses[n], near=True)
        if not (wide.ok[0] and np.all(np.isfinite(wide.poses[0]))):
            return False
        candidates = np.stack([poses[n], wide.poses[0]])[:, None] if ok[n] else wide.poses[None]
        agree = scan_agreement(seq.ranges[[i]], seq.angles[[i]], seq.ranges[[j]], seq.angles[[j]], candidates)[:, 0]
        if ok[n] and agree[-1] <= agree[0]:
            return False
        poses[n], cov[n], ok[n] = wide.poses[0], wide.cov[0], True
        self.arbitration_swaps += 1
        return True

    def _ask_fallback(self, seq: Sequence, i: int, j: int, guess: np.ndarray, near: bool = False) -> Estimates:
        """The fallback's estimate of pair (i, j); a coarse-to-fine matcher's coarse search is seeded with
        ``guess``, this pair's answer so far: the same answer, found sooner. ``near`` (a short step, an unsure
        proposal): its coarse search starts with the headings within ``fallback_turn_deg`` of ``guess``'s."""
        if isinstance(self.fallback, CoarseToFineCSM) and np.all(np.isfinite(guess)):
            return self.fallback.estimate(seq, [i], [j], seeds=np.asarray(guess, np.float64)[None],
                                          turn_deg=self.fallback_turn_deg if near else 0.0)
        return self.fallback.estimate(seq, [i], [j])

    def reset_counts(self) -> None:
        """Zero the counters (``gridodom.compare`` does before each benchmark)."""
        self.pairs = self.fallbacks = self.escalations = self.score_escalations = self.short_escalations = 0
        self.walks = self.walked_pairs = 0
        self.arbitrations = self.arbitration_swaps = 0
        if isinstance(self.fallback, CoarseToFineCSM):
            self.fallback.near_heading = self.fallback.widened = 0

    def counts_note(self) -> str:
        """The counters in words, for the comparison tables."""
        return (f"{self.walked_pairs} of {self.pairs} pairs moved their small window ({self.walks} moves), "
                f"{self.escalations} re-matched with the full window "
                f"({self.escalations - self.score_escalations - self.short_escalations} best still on the small "
                f"window's border, {self.score_escalations} poor score"
                + (f", {self.short_escalations} short step" if self.escalate_short_factor > 0 else "")
                + f"), {self.fallbacks} kept the network's estimate"
                + (f", {self.arbitrations} wide windows asked the fallback too ({self.arbitration_swaps} took its answer)"
                   if self.arbitrate_window_m else "")
                + (f"; {self.fallback.near_heading} fallback matches searched the headings within "
                   f"{self.fallback_turn_deg:g} deg of the answer so far first ({self.fallback.widened} widened)"
                   if self.fallback_turn_deg else ""))

    def _poor(self, score: float) -> bool:
        """A best mean likelihood below ``escalate_score_factor`` x the median of the recent pairs'."""
        if self.escalate_score_factor <= 0 or len(self._scores) < min(10, self._scores.maxlen):
            return False
        # statistics.median: the same value as np.median, without turning the deque into an array
        return score < self.escalate_score_factor * float(statistics.median(self._scores))

    def _short(self, pose: np.ndarray) -> bool:
        """A step below ``escalate_short_factor`` x the median of the recent steps, in translation and heading
        (heading: at least ``SHORT_TURN_FLOOR_RAD``, so that straight runs, whose median turn is ~0, count)."""
        if self.escalate_short_factor <= 0 or len(self._steps) < min(10, self._steps.maxlen):
            return False
        dist, turn = _step_size(pose)
        f = self.escalate_short_factor
        return (dist < f * statistics.median(s[0] for s in self._steps)
                and turn < max(f * statistics.median(s[1] for s in self._steps), SHORT_TURN_FLOOR_RAD))


SHORT_TURN_FLOOR_RAD = float(np.radians(1.0))  # a step turning less than this counts as not turning


def _step_size(pose: np.ndarray) -> tuple[float, float]:
    """(metres, radians) of a relative pose."""
    return float(np.hypot(pose[0], pose[1])), float(abs(se2.wrap_angle(pose[2])))


class _PreparedScans:
    """``scan_points`` of a sequence's scans as reference and as query, each computed once."""

    def __init__(self, seq: Sequence, config: MatcherConfig):
        self.seq, self.config = seq, config
        self._ref: dict[int, np.ndarray] = {}
        self._qry: dict[int, np.ndarray] = {}

    def reference(self, i: int) -> np.ndarray:
        if i not in self._ref:
            self._ref[i] = scan_points(self.seq.scan(i), self.config, query=False, name=f"scan {i}")
        return self._ref[i]

    def query(self, i: int) -> np.ndarray:
        if self.config.beam_stride <= 1 and self.config.voxel_m <= 0:
            return self.reference(i)  # no decimation: the same points
        if i not in self._qry:  # the range limits again (no-op), then the query's decimation
            self._qry[i] = scan_points(self.reference(i), self.config, query=True, name=f"scan {i}")
        return self._qry[i]


def hybrid_from_checkpoint(checkpoint, csm_config: str = "configs/csm.yaml", overrides=(),
                           precision: str = "auto", fallback_coarse=None, fallback_fine=None,
                           search: SearchOptions | None = None, **kw) -> HybridOdometry:
    """Factory for the comparison config: a network checkpoint plus the CSM's matcher config.

    The network (``NetworkEstimator``) searches as ``search`` says (None: the
    checkpoint's ``inference`` record), with the keywords that are fields of
    ``gridodom.search.SearchOptions`` (``passes``, ``starts``, ``motion_start``, ...; None: left as
    they are) changed on top; the rest go to ``HybridOdometry``. ``fallback_coarse`` /
    ``fallback_fine``: overrides of ``csm_config`` for a coarse-to-fine matcher that escalated pairs go
    to instead of the full window (keyframe logs). Without ``search`` the network matches no
    keyframes unless ``keyframe_m`` is given: the CSM re-matches every consecutive pair anyway, and
    keyframe matches would cost passes for a proposal it refines. Nor does it run the record's proposer
    network unless ``proposer_passes`` is given: the network runs the proposer's passes itself.
    """
    fields = {k: v for k, v in ((k, kw.pop(k)) for k in SEARCH_FIELDS if k in kw) if v is not None}
    if search is None:
        fields = {"keyframe_m": 0.0, **fields}
    network = NetworkEstimator.from_checkpoint(checkpoint, precision=precision, search=search, **fields)
    if search is None and network.search.proposes and "proposer_passes" not in fields:
        # a record whose proposer network runs the first passes: this network runs them itself (the small
        # window refines the proposal, and the hybrid drifted more on the simulator where the proposal was less
        # precise: results/cost)
        own = {} if "passes" in fields else {"passes": network.passes + network.proposer_passes}
        network.search = network.search.replace(proposer_passes=0, proposer_keyframe_passes=0, **own)
    cfg = load_config(CSMConfig, csm_config if csm_config else None, list(overrides))
    fallback = None
    if fallback_coarse is not None or fallback_fine is not None:
        coarse = load_config(CSMConfig, csm_config if csm_config else None, list(fallback_coarse or ()))
        fine = load_config(CSMConfig, csm_config if csm_config else None, list(fallback_fine or ()))
        fallback = CoarseToFineCSM(coarse.matcher, fine.matcher, name="csm-wide")
    return HybridOdometry(network, dataclasses.replace(cfg.matcher, method="bnb"), fallback=fallback, **kw)
