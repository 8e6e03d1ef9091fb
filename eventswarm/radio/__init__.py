"""The channel and the protocol's packets.

:mod:`~eventswarm.radio.medium` is the medium's Python face (parameters, loss,
CSMA, counters), :mod:`~eventswarm.radio.rules` its compiled rules (who hears a
packet, how each reception ends, the listen window), and
:mod:`~eventswarm.radio.packets` the protocol's two packet kinds.
"""
