"""VictimVotes: a sweep's victim reports voted over the victim sensor's updates.

During a SCAN (and while an operator drives a handed-over robot) the executive reads the
robot's ``victim_detections`` input at every new sensor update (:meth:`VictimVotes.collect`):
each cell reported gets one vote and its strongest certainty of that update. At the sweep's end
(:meth:`VictimVotes.reports`) a cell is reported to the task when it got votes in at least
``repeat_fraction`` of the updates (a victim in view is reported at every update, a decoy's
false alarm at random ones), at high certainty when its mean certainty reaches
``high_certainty``.
"""

from __future__ import annotations

import dataclasses

from maxq.domains.usar.interface import Detection
from systems.victim_sensor import decode_detections


@dataclasses.dataclass
class VictimVotes:
    """The votes of the current sweep."""

    detections: dict = dataclasses.field(default_factory=dict)  # cell -> (votes, sum certainty)
    detection_updates: int = 0  # victim-sensor updates seen during the current sweep
    detection_time: float = -1.0  # time of the last victim-sensor update used (s)

    def clear_votes(self) -> None:
        """A new sweep begins."""
        self.detections, self.detection_updates = {}, 0

    def collect(self, detection_vector, since: float, grid) -> None:
        """Counts the sensor's update in ``detection_vector``
        (:func:`systems.victim_sensor.decode_detections`) if it is new and not older than
        ``since`` (s); ``grid``: an :class:`~systems.executive.geometry.ExecutiveGrid`."""
        t_det, dets = decode_detections(detection_vector)
        if t_det <= self.detection_time or t_det < since:
            return
        self.detection_time = t_det
        self.detection_updates += 1
        strongest: dict = {}
        for d in dets:
            cell = grid.cell_of(d["x"], d["y"])
            strongest[cell] = max(strongest.get(cell, 0.0), float(d["certainty"]))
        for cell, cert in strongest.items():
            count, total = self.detections.get(cell, (0, 0.0))
            self.detections[cell] = (count + 1, total + cert)

    def reports(self, *, repeat_fraction: float, high_certainty: float, height: int,
                width: int) -> tuple[Detection, ...]:
        """The sweep's victim reports in the ``height`` x ``width`` world, by cell."""
        need = max(1.0, repeat_fraction * self.detection_updates)
        return tuple(Detection(row=r, col=c, high_certainty=total / count >= high_certainty)
                     for (r, c), (count, total) in sorted(self.detections.items())
                     if count >= need - 1e-9 and 0 <= r < height and 0 <= c < width)


__all__ = ["VictimVotes"]
