"""The WebSocket fan-out: messages posted from any thread (ROS callbacks, job watchers) go to each
connected client's bounded queue in the server's event loop; a slow client loses its oldest
messages, never stalls the others or the poster. No rclpy here."""

from __future__ import annotations

import asyncio
import json
import threading
from typing import Any

#: what a client can subscribe to (``?topics=joint_states,jobs``); all by default
TOPICS = ("joint_states", "reports", "events", "jobs")


class Subscriber:
    def __init__(self, loop: asyncio.AbstractEventLoop, topics: set[str], size: int) -> None:
        self.loop, self.topics = loop, topics
        self.queue: asyncio.Queue[str] = asyncio.Queue(maxsize=size)
        self.dropped = 0

    def put(self, text: str) -> None:
        """In the loop's thread."""
        if self.queue.full():
            self.queue.get_nowait()
            self.dropped += 1
        self.queue.put_nowait(text)


class StreamHub:
    def __init__(self, queue_size: int = 256) -> None:
        self.queue_size = queue_size
        self._subscribers: list[Subscriber] = []
        self._lock = threading.Lock()

    def wants(self, topic: str) -> bool:
        """Whether anyone listens to `topic` (skip building messages nobody reads)."""
        return any(topic in s.topics for s in self._subscribers)

    def subscribe(self, topics: set[str]) -> Subscriber:
        subscriber = Subscriber(asyncio.get_running_loop(), topics, self.queue_size)
        with self._lock:
            self._subscribers = [*self._subscribers, subscriber]
        return subscriber

    def unsubscribe(self, subscriber: Subscriber) -> None:
        with self._lock:
            self._subscribers = [s for s in self._subscribers if s is not subscriber]

    def post(self, topic: str, message: dict[str, Any]) -> None:
        """Send `message` (JSON-able, given ``"type": topic`` is added) to every subscriber of `topic`."""
        targets = [s for s in self._subscribers if topic in s.topics]
        if not targets:
            return
        try:
            text = json.dumps({"type": topic, **message}, allow_nan=False, default=str)
        except ValueError:  # NaN or infinity: not JSON (the poster should have made it null)
            return
        for subscriber in targets:
            try:
                subscriber.loop.call_soon_threadsafe(subscriber.put, text)
            except RuntimeError:  # its loop has closed: the server is stopping
                pass
