"""Diagrams: the typed Scenario and the builders that wire systems into Diagrams.

* :mod:`diagrams.scenario`: ``Scenario`` (every setting of a simulation and of a mission) /
  ``load_scenario`` (``scenarios.yaml``: Defaults, OneOfEverything, Mission, the Table 7 and
  section 6.1 configurations, Fig13, Fig13Thesis); :mod:`diagrams.typed_yaml` loads it.
* :mod:`diagrams.robot`: ``AddP3at`` (one P3AT model instance ``robot<k>``) and
  ``AddRobotSystems`` (GroundTruth, Ins, WheelSensors, WheelDrive, MoveController, exported
  ``robot<k>.*`` ports).
* :mod:`diagrams.rescue`: ``MakeRescueDiagram(*, scenario, meshcat=None) -> RescueDiagram`` and
  ``MakeSimulator``.
* :mod:`diagrams.static_geometry`: anchoring the static world's geometry (speed).
* :mod:`diagrams.driver`: ``PrimitiveDriver``, scripted primitive execution without an executive.
* :mod:`diagrams.mission`: ``MakeMissionDiagram(*, scenario, meshcat=None, learner=None)``:
  the rescue diagram with senses, the team's ``FrontierMap``, the ``MissionMonitor`` and (with a
  Meshcat) the ``MapVisualizer``; ``LocalMeshcat`` (a Meshcat bound to localhost).
* :mod:`diagrams.mission_runner`: ``run_mission(MissionOptions)``, a mission end to end.
* :mod:`diagrams.cli`: the command-line options every script in ``scripts/`` shares.
"""
