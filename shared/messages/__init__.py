"""Messages and the wire: the message types, their codec and wire schemas, the stream table,
columns of recorded messages, model files."""
