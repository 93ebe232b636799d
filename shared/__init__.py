"""roboinfant: a one-eyed, two-wheeled robot brought up on a Zenoh bus.

Its folders are its floors: ``runtime`` (the bus node, the step contract and its runner),
``messages`` (the types, the wire, the stream table) and ``science`` (what the services share)
stand under the services (``roboinfant.tracker`` ...); ``tools`` and ``recording`` above them;
``lab`` and ``cli`` at the top. ``api`` is what a user's own service imports."""
