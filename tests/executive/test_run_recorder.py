"""The run recorder's pick bookkeeping: a pick lasts from its approach to the next round's perception,
and the test lift's frames in between do not end it."""

from __future__ import annotations

from executive.run import RunRecorder
from tests.executive.nodes.fake_world import context, frame_with_boxes
from twin.episode import PickRecord


class _Monitor:
    def __init__(self) -> None:
        self.active, self.ended = False, 0

    def begin(self, target) -> None:
        self.active = True

    def observe(self, phase: str = "") -> None:
        pass

    def end(self, phase: str = "") -> PickRecord:
        # The real record type, so a field the recorder reads cannot drift from what the monitor returns.
        self.active, self.ended = False, self.ended + 1
        return PickRecord(target_index=None, picked_label="box")


def test_a_mid_pick_frame_does_not_end_the_pick_but_the_next_round_s_does():
    ctx = context()
    monitor = _Monitor()
    recorder = RunRecorder(ctx, None, monitor)
    frame = frame_with_boxes([])
    ctx.events.emit("perceived", frame=frame, node="Perceive", mid_pick=False)
    ctx.events.emit("segment_started", segment="to_pregrasp", trajectory=None, target=0)
    assert monitor.active and recorder.picks == 1
    for name in ("PerceiveGripped", "PerceiveLifted"):
        ctx.events.emit("perceived", frame=frame, node=name, mid_pick=True)
    assert monitor.active and not recorder.pick_records
    ctx.events.emit("perceived", frame=frame, node="Perceive", mid_pick=False)
    assert not monitor.active and monitor.ended == 1 and len(recorder.pick_records) == 1
