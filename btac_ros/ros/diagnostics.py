"""A node's health on /diagnostics: a level, a message and its counters."""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
          'ERROR': DiagnosticStatus.ERROR, 'STALE': DiagnosticStatus.STALE}


class Counters(dict):
    """Named event counters; :meth:`take_new` tells whether any grew since the last call."""

    def __init__(self, names):
        super().__init__(dict.fromkeys(names, 0))
        self._seen = 0

    def add(self, name, n=1):
        """Increase counter ``name`` by ``n``."""
        self[name] = self.get(name, 0) + n

    def take_new(self):
        """Return True when the total count grew since the last call."""
        total = sum(self.values())
        grew, self._seen = total > self._seen, total
        return grew


def diagnostic_array(stamp, name, level, message, values):
    """Return a DiagnosticArray with one status; ``values`` is a {key: value} dict."""
    status = DiagnosticStatus(level=LEVELS[level], name=name, message=message,
                              hardware_id='btac_ros')
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [status]
    return msg
