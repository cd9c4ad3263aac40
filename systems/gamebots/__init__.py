"""The USARSim Gamebots server of the diagram: protocol (parsing, formatting, the frame
conversion), the loopback listener, the session state machine, the LeafSystem, the P3AT's
CONF/GEO description, session recording and replay, and a minimal client. See
``docs/usarsim_protocol.md`` and :mod:`diagrams.gamebots`."""
