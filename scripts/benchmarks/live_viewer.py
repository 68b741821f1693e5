"""A Foxglove viewer for the benchmarks: connects to live_view with foxglove.sdk.v1 (Python
websockets), subscribes to every channel advertised and counts the messages per topic, so the
bridge does all the work a Foxglove window connected to it would make it do."""
from __future__ import annotations

import json
import threading


class Viewer:
    def __init__(self, url: str, timeout: float = 60.0):
        self.url, self.counts, self._topics = url, {}, {}
        self._ready, self.error = threading.Event(), None
        self._thread = threading.Thread(target=self._run, args=(timeout,), daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout):
            raise RuntimeError(f"no viewer connection to {url}: {self.error}")

    def _run(self, timeout: float) -> None:
        from websockets.exceptions import ConnectionClosed
        from websockets.sync.client import connect
        try:
            with connect(self.url, subprotocols=["foxglove.sdk.v1"], open_timeout=timeout,
                         max_size=None) as ws:
                self._ws = ws
                for frame in ws:
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        if msg["op"] == "advertise":
                            subs = []
                            for channel in msg["channels"]:
                                sub = len(self._topics) + 1
                                self._topics[sub] = channel["topic"]
                                subs.append({"id": sub, "channelId": channel["id"]})
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                            self._ready.set()
                    elif frame[0] == 1:
                        topic = self._topics[int.from_bytes(frame[1:5], "little")]
                        self.counts[topic] = self.counts.get(topic, 0) + 1
        except ConnectionClosed:
            pass
        except OSError as err:
            self.error = err

    def close(self) -> None:
        self._ws.close()
        self._thread.join(10)
