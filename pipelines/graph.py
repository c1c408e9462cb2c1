"""A graph of stages: every item produced flows on to each later stage that accepts it.

Stages are kept in topological order. An input item is offered to every stage in order; the items a
stage produces are offered to the stages after it (depth first, so one pass's results reach the
alarm stage before the next input is read). The graph's outputs are every item any stage
produced, in that order, which makes a run a pure function of its input sequence: the live, replay
and batch runners feed the same items and get the same outputs.

:func:`build_graph` makes the monitoring graph of a ``configs/pipelines/*.toml`` file (see
:mod:`pipelines.config`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

from pipelines.stage import Stage

if TYPE_CHECKING:
    from pipelines.baseline import Baseline
    from pipelines.config import PipelineConfig
    from shm.alarms import AlarmConfig

__all__ = ["Graph", "GraphState", "build_graph"]

GraphState = dict[str, Any]


class Graph:
    """Stages in topological order; state is a dict of stage name to stage state."""

    def __init__(self, stages: Sequence[Stage[Any]]) -> None:
        names = [s.name for s in stages]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"stage names must be unique; repeated: {', '.join(sorted(dup))}")
        self.stages = tuple(stages)

    def stage(self, name: str) -> Stage[Any]:
        """The stage called ``name``."""
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"no stage {name!r}; stages: {', '.join(s.name for s in self.stages)}")

    def initial_state(self) -> GraphState:
        """Every stage's initial state."""
        return {s.name: s.initial_state() for s in self.stages}

    def _propagate(self, state: GraphState, item: Any, start: int, out: list[Any]) -> None:
        for i in range(start, len(self.stages)):
            st = self.stages[i]
            if st.accepts(item):
                state[st.name], produced = st.step(state[st.name], item)
                for p in produced:
                    out.append(p)
                    self._propagate(state, p, i + 1, out)

    def step(self, state: GraphState, item: Any) -> tuple[GraphState, list[Any]]:
        """Offer one input item to the graph."""
        state = dict(state)
        out: list[Any] = []
        self._propagate(state, item, 0, out)
        return state, out

    def flush(self, state: GraphState) -> tuple[GraphState, list[Any]]:
        """Flush every stage in order; flushed items flow on to later stages."""
        state = dict(state)
        out: list[Any] = []
        for i, st in enumerate(self.stages):
            state[st.name], produced = st.flush(state[st.name])
            for p in produced:
                out.append(p)
                self._propagate(state, p, i + 1, out)
        return state, out

    def run(self, items: Iterable[Any], *, state: GraphState | None = None,
            flush: bool = True) -> tuple[GraphState, list[Any]]:
        """Run over ``items`` (then flush); returns the final state and all outputs."""
        st = self.initial_state() if state is None else state
        out: list[Any] = []
        for it in items:
            st, o = self.step(st, it)
            out.extend(o)
        if flush:
            st, o = self.flush(st)
            out.extend(o)
        return st, out

    def snapshot(self, state: GraphState) -> dict[str, Any]:
        """JSON-ready image of every stage's state."""
        return {s.name: s.snapshot(state[s.name]) for s in self.stages}

    def restore(self, image: dict[str, Any]) -> GraphState:
        """Inverse of :meth:`snapshot`; stages missing from ``image`` start fresh."""
        return {s.name: s.restore(image[s.name]) if s.name in image else s.initial_state() for s in self.stages}


def build_graph(config: PipelineConfig, *, baseline: Baseline | None = None,
                alarms: AlarmConfig | None = None) -> Graph:
    """The monitoring graph of a pipeline configuration (see :func:`pipelines.config.load_pipeline_config`).

    segmentation → one stage per ``[[methods]]`` → baseline scoring → alarm policy.

    With ``site = ""`` the segmentation takes every site's data and the outputs go to topics of the
    site ``"any"``; the runners build the graph for the site of the data instead (the batch runner
    per file, the live monitor once the first message has arrived).
    """
    from pipelines.selection import required_sensors
    from pipelines.stages.alarm import AlarmStage
    from pipelines.stages.methods import MethodStage
    from pipelines.stages.scoring import ScoringStage
    from pipelines.stages.segmentation import SegmentationStage

    methods = config.methods
    cache: dict[tuple[int, int], tuple[Any, Any, set[str]]] = {}

    def required(bridge: Any, train: Any) -> set[str]:
        # asked on every message while a pass is pending: remember the answer per asset-info object
        hit = cache.get((id(bridge), id(train)))
        if hit is not None and hit[0] is bridge and hit[1] is train:
            return hit[2]
        if len(cache) > 256:
            cache.clear()
        names = required_sensors(methods, bridge, train)
        cache[(id(bridge), id(train))] = (bridge, train, names)
        return names

    stages: list[Stage[Any]] = [SegmentationStage(config.segmentation, site=config.site, required_sensors=required,
                                                 overrides=config.bridges)]
    stages += [MethodStage(m) for m in config.methods]
    out_site = config.site or "any"
    stages.append(ScoringStage(baseline, adapters={m.name: m.adapter for m in config.methods}, site=out_site))
    if alarms is not None:
        stages.append(AlarmStage(alarms, site=out_site))
    return Graph(stages)
