"""The bus runtime: the node, liveliness, parking, dedupe, the claim, the join, the step contract
and its runner, the outbox, asking, the service main, security, configuration, users' services
and the test double."""
