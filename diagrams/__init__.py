"""Diagrams: the typed Scenario and the builders that wire systems into Diagrams.

* :mod:`diagrams.scenario`: ``Scenario`` / ``load_scenario`` (``scenarios.yaml``: Defaults,
  OneOfEverything, Fig13, Fig13Thesis).
* :mod:`diagrams.robot`: ``AddP3at`` (one P3AT model instance ``robot<k>``) and
  ``AddRobotSystems`` (GroundTruth, Ins, WheelSensors, WheelDrive, MoveController, exported
  ``robot<k>.*`` ports).
* :mod:`diagrams.rescue`: ``MakeRescueDiagram(*, scenario, meshcat=None) -> RescueDiagram`` and
  ``MakeSimulator``.
* :mod:`diagrams.static_geometry`: anchoring the static world's geometry (speed).
* :mod:`diagrams.driver`: ``PrimitiveDriver``, scripted primitive execution without an executive.
* :mod:`diagrams.mission`: ``MakeMissionDiagram(*, scenario, meshcat=None, learner=None) -> MissionDiagram``:
  the rescue diagram with senses, the team's ``FrontierMap``, the ``MissionMonitor`` and (with a
  Meshcat) the ``MapVisualizer``; ``LocalMeshcat`` (a Meshcat bound to localhost).
"""
