"""Who is talking on an input: one publisher, and the same one.

A second publisher on an input a node acts on (a stale driver's twin
republishing the last encoder angles, a forgotten `ros2 topic pub`) is a
fault, seen two ways:

- the graph's publisher count, sampled by the node (`publishers`);
- the publication sequence numbers of what arrives (`arrived`): one
  publisher's go up by one per message (a lost message skips some), so a
  message that does not continue the sequence by at most MAX_SKIP comes
  from another source. The node locks onto one source and refuses the rest.

Without a second publisher ever seen, a broken sequence is a restarted
source (its numbers start again): the lock moves to it, with a note; if the
old numbers then go on, it was a second source after all, one the sampled
count (10 Hz) has not shown yet: a second publisher counts as seen from
then on. Once a second publisher was seen, the lock never moves by itself:
if the source locked on falls silent and another goes on (the driver died
behind a twin), the input stays refused until `reset()` (the node's
deactivate/activate). Without the publisher's identity (rclpy's callbacks
do not give it) a flood whose numbers overtake the source's can take the
lock while both talk: the input then stays refused once the flood has
gone, until reset() - a stop, the safe side.
"""

MAX_SKIP = 100    # messages one source may lose in a row and still be itself


class SourceLock:
    def __init__(self, topic, allow_several=False):
        self.topic = topic
        self.allow_several = allow_several
        self.count = None            # publishers in the last sample of the graph
        self.seen_several = False    # a second publisher was seen since the last reset
        self.last_sequence = None
        self.previous_lock = None    # the numbers locked on before the last relock
        self.refused = 0             # messages refused since the count was last above 1
        self.relocks = 0

    def reset(self):
        """Forget the source (the operator restarted the node's activity)."""
        self.seen_several = False
        self.last_sequence = None
        self.previous_lock = None
        self.refused = 0

    def publishers(self, count):
        """The graph's publisher count for the topic, sampled."""
        self.count = count
        if count > 1 and not self.allow_several:
            self.seen_several = True

    def arrived(self, sequence):
        """Whether to act on a message with this publication sequence number (None
        or 0 where the middleware gives none: judged by the count alone)."""
        if self.allow_several:
            return True
        if not sequence:
            return self.fault is None
        last = self.last_sequence
        if last is None or last < sequence <= last + MAX_SKIP:
            self.last_sequence = sequence
            return self.fault is None
        previous = self.previous_lock
        if previous is not None and previous < sequence <= previous + MAX_SKIP:
            self.seen_several = True     # the old numbers go on: two sources, not a restart
            self.previous_lock = sequence
        if not self.seen_several:       # the one source restarted
            self.previous_lock, self.last_sequence = last, sequence
            self.relocks += 1
            return self.fault is None
        if self.count is None or self.count <= 1:   # while both talk, the count is the fault
            self.refused += 1
        return False

    @property
    def fault(self):
        """Why the input is not trusted now (None when it is)."""
        if self.allow_several:
            return None
        if self.count is not None and self.count > 1:
            return f'{self.count} publishers on {self.topic}'
        if self.refused:
            return (f'{self.topic}: a second publisher was seen, and {self.refused} messages '
                    'since did not come from the source locked on (deactivate and activate '
                    'the node to accept a new one)')
        return None
