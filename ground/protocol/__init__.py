"""Ground-station side of the link: binding to the C protocol core and the link transports.

Modules (import them directly; this package imports nothing heavy so that ``wnc --help`` stays
instant):

* :mod:`ground.protocol.core` — Pythonic wrapper of the C core (``Transmitter``, ``Receiver``,
  ``Reconstructor``, ``encode_frame``/``Decoder``, ``delay``) over the cffi extension
  ``_wnc_core`` built by ``make build`` (:mod:`ground.protocol._build`, cdef derived from the
  headers by :mod:`ground.protocol._cdef`);
* :mod:`ground.protocol.mavlink_dialect` — the pymavlink dialect generated from the same
  ``wnc.xml`` (independent Python codec);
* :mod:`ground.protocol.reference` — numpy reference of the §3.2.9 reconstruction schemes;
* :mod:`ground.protocol.fig33` — thesis Fig. 3.3 (reconstruction error versus T);
* :mod:`ground.protocol.node_config` — the node description ``firmware/config/<plant>.toml``
  (T_s, r_p, signals, scaling, safe values), read by the firmware build too.
"""

__all__: list[str] = []
