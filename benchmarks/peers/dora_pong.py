"""dora-rs pong node: answers each ping with the same array. Run by ``dora run``."""

from dora import Node


def main() -> None:
    node = Node()
    for event in node:
        if event["type"] == "INPUT":
            node.send_output("pong", event["value"])
        elif event["type"] == "STOP":
            break


main()
