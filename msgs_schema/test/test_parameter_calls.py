"""parameter_calls.call_until_taken: a request that changes the node is sent again only while
its change does not show (a dropped answer of a resume that was carried out would otherwise be
followed by a second resume, answered "not paused")."""
import pytest
from rclpy.task import Future

from msgs_schema.parameter_calls import NoAnswer, call_until_taken


class Service:
    """A node's service whose attempts go as ``fates`` says, one per request: "answer" (carried
    out, answered at the next spin), "lost" (carried out, its answer dropped) or "unsent"
    (never arrived); the change shows in ``taken``."""

    def __init__(self, *fates):
        self.fates, self.requests, self.taken, self.pending = list(fates), 0, False, []

    def request(self) -> Future:
        fate = self.fates[min(self.requests, len(self.fates) - 1)]
        self.requests += 1
        future = Future()
        if fate != "unsent":
            if self.taken:
                self.pending.append((future, "not paused"))  # a second resume is refused
            else:
                self.taken = True
                if fate == "answer":
                    self.pending.append((future, "resumed"))
        return future

    def spin_once(self, timeout_sec: float) -> None:
        while self.pending:
            future, answer = self.pending.pop()
            future.set_result(answer)


@pytest.mark.parametrize("fates, answer, requests", [
    (("answer",), "resumed", 1),
    (("lost",), None, 1),             # carried out: not sent again, though never answered
    (("unsent", "answer"), "resumed", 2),
    (("unsent", "unsent", "lost"), None, 3),
])
def test_sent_again_only_while_the_change_does_not_show(fates, answer, requests):
    service = Service(*fates)
    got = call_until_taken(service, service.request, lambda: service.taken, 30.0, "resume",
                           attempt_s=0.1)
    assert got == answer and service.requests == requests


def test_no_answer_and_no_change_is_refused_with_what_was_asked():
    service = Service("unsent")
    with pytest.raises(NoAnswer, match="no reply to resume within 0.5 s"):
        call_until_taken(service, service.request, lambda: service.taken, 0.5, "resume",
                         attempt_s=0.1)
    assert service.requests >= 2
