"""btac_ros.ros.service_call: a request whose response is lost is sent again (no ROS here)."""
import time

from btac_ros.ros import service_call


class Future:
    def __init__(self):
        self.response = None

    def done(self):
        return self.response is not None

    def result(self):
        return self.response


class Client:
    """A client whose server answers copy k after ``delays[k]`` s (None: the answer is lost)."""

    def __init__(self, delays):
        self.delays = list(delays)
        self.sent = []  # (future, send time, delay)
        self.removed = []

    def call_async(self, request):
        future = Future()
        self.sent.append((future, time.monotonic(), self.delays[len(self.sent)]))
        return future

    def spin(self):
        for k, (future, at, delay) in enumerate(self.sent):
            if delay is not None and time.monotonic() >= at + delay and not future.done():
                future.response = f'answer to copy {k}'

    def remove_pending_request(self, future):
        self.removed.append(future)


def spin_until(client):
    def until(condition, seconds):
        end = time.monotonic() + seconds
        while not condition():
            if time.monotonic() > end:
                return False
            client.spin()
            time.sleep(0.001)
        return True
    return until


def test_an_answered_request_is_sent_once():
    client = Client([0.0])
    assert service_call.call(client, 'r', spin_until(client), 5.0, resend=0.2) == \
        'answer to copy 0'
    assert len(client.sent) == 1


def test_a_lost_response_is_asked_for_again():
    client = Client([None, None, 0.0])
    assert service_call.call(client, 'r', spin_until(client), 5.0, resend=0.05) == \
        'answer to copy 2'
    assert len(client.sent) == 3
    assert len(client.removed) == 3  # every copy forgotten, the answered one too


def test_a_slow_answer_to_the_first_copy_is_taken():
    client = Client([0.15, None, None, None, None])
    assert service_call.call(client, 'r', spin_until(client), 5.0, resend=0.05) == \
        'answer to copy 0'


def test_no_answer_at_all_returns_none_after_the_timeout():
    client = Client([None] * 100)
    start = time.monotonic()
    assert service_call.call(client, 'r', spin_until(client), 0.2, resend=0.05) is None
    assert time.monotonic() - start >= 0.2
    assert len(client.removed) == len(client.sent)
