"""The live ground station (``wnc station run``): the ground node on the host's monotonic clock.

Modules, one job each: :mod:`~ground.station.port` opens the radio's serial port,
:mod:`~ground.station.inputs` checks the node description against the controller file,
:mod:`~ground.station.supervision` watches the measurement link, :mod:`~ground.station.loop`
is the real-time loop, :mod:`~ground.station.realtime` its scheduling and collector helpers,
:mod:`~ground.station.record` keeps what a run did, and the outputs
(:mod:`~ground.station.console`, :mod:`~ground.station.bus`,
:mod:`~ground.station.mavlink_out`) publish telemetry and events.
"""
