"""A service call that survives a lost response: the request is sent again.

Fast DDS drops a response when the server has not yet matched the client's response reader
(it waits 100 ms, then logs "failed to send response (timeout): client will not receive
response"), although the client's ``service_is_ready()`` already holds: that only says the
client sees the server's request reader. The caller would wait for good. So a request that
gets no answer within ``resend`` s is sent again, until ``timeout``. For requests that may be
served twice (setting a parameter, a reset).
"""
import time

RESEND = 1.0  # s without an answer before the request is sent again


def call(client, request, spin_until, timeout: float, resend: float = RESEND):
    """Return the response to ``request``, or None when none came within ``timeout`` s.

    ``spin_until(condition, seconds)`` spins the client's node until ``condition()`` holds
    (True) or ``seconds`` pass (False). The service must be ready (``client.service_is_ready``).
    The first answer to any of the copies sent is taken (a slow server is not hurried); the
    others are forgotten.
    """
    deadline = time.monotonic() + timeout
    futures = []
    try:
        while True:
            futures.append(client.call_async(request))
            left = deadline - time.monotonic()
            if spin_until(lambda: any(f.done() for f in futures), max(0.0, min(resend, left))):
                return next(f for f in futures if f.done()).result()
            if time.monotonic() >= deadline:
                return None
    finally:
        for future in futures:
            client.remove_pending_request(future)
