"""Meshcat drawings of a virtual-fixture run, and replay files anyone can open offline.

Modules (import them directly; this package imports nothing):

- ``geometry``: the pure geometry of the drawing (unit directions, poses, arcs, deviation
  levels); numpy and RigidTransform only.
- ``drawing``: the Meshcat primitives (triads, arrows, the fixture, the deviation marker),
  their colours, ``ROOT`` and the default camera pose.
- ``fixture_visualizer``: ``FixtureVisualizer``, the 30 Hz LeafSystem that animates the
  scene from a running diagram.
- ``diagrams``: ``AddRunVisualization`` and ``AddStationVisualization``, which add a
  MeshcatVisualizer and a FixtureVisualizer to a DiagramBuilder.
- ``replay``: ``start_replay_recording`` and ``export_replay`` (a self-contained HTML).

The drawing's sizes and scales are ``vfdrake.config.visualization.VisualizationParams``.
"""
