"""Task layer: specification, automata, task model, auctions, transport, agents (``skillweave.coordinator``)."""

# where a world listens and its robots connect by default; here, not in zenoh_bus, so that the
# command line names it in its help without loading the transport (events, signing: 20-40 ms)
LOOPBACK = "tcp/127.0.0.1:7447"
