"""Task layer: specification, automata, task model, auctions, transport, agents (``skillweave.coordinator``)."""
