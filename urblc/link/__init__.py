"""Live links to controllers: the wire protocol (stdlib only) and the command sources."""
