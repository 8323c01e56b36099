"""IEEE 802.15.4 (2.4 GHz O-QPSK, 250 kbit/s) radio channel model.

- :mod:`emulator.radio.params`: :class:`RadioParams` from ``data/truetime_default.toml``
  (thesis §3.2.11 TrueTime set + IEEE 802.15.4-2006 constants, each with its source).
- :mod:`emulator.radio.phy`: airtime, log-distance path loss, noise floor, O-QPSK BER, PER.
- :mod:`emulator.radio.network`: :class:`RadioNetwork`, the event-driven CSMA-CA/ACK MAC with
  interframe spacing and one frame at a time per receiver (preamble lock).
- :mod:`emulator.radio.impairments`: Gilbert-Elliott burst loss, per transmission or in time.
- :mod:`emulator.radio.trace`: :class:`FrameTrace`, :class:`Delivery`, numpy/CSV export.
"""

from emulator.radio.impairments import GilbertElliott, TimeGilbertElliott
from emulator.radio.network import RadioNetwork
from emulator.radio.params import DEFAULT_FILE, RadioParams, load_radio_params
from emulator.radio.trace import Delivery, FrameTrace, trace_to_array, trace_to_csv

__all__ = [
    "DEFAULT_FILE",
    "Delivery",
    "FrameTrace",
    "GilbertElliott",
    "RadioNetwork",
    "RadioParams",
    "TimeGilbertElliott",
    "load_radio_params",
    "trace_to_array",
    "trace_to_csv",
]
