"""Who is talking on an input: one publisher, and the same one.

A second publisher on an input a node acts on (a stale driver's twin
republishing the last encoder angles, a forgotten `ros2 topic pub`) is a
fault, seen two ways:

- the graph's publisher count, sampled by the node (`publishers`);
- the publication sequence numbers of what arrives (`arrived`): one
  publisher's go up by one per message (a lost message skips some), so a
  message that does not continue the sequence by at most MAX_SKIP comes
  from another source. The node locks onto one source and refuses the rest.
  While several publish, each other source's numbers are followed too (a
  track each): a message goes to the track it continues most closely, and
  on a tie to another source's, so a flood whose numbers run past the
  locked source's does not take the lock, and once it is gone the source
  locked on is acted on again. (Without the publisher's identity, which
  rclpy does not give, a source that overtakes a slower one's numbers swaps
  tracks with it: the input then stays refused until reset(), still safe.)

Without a second publisher ever seen, a broken sequence is a restarted
source (its numbers start again): the lock moves to it, with a note. Once a
second publisher was seen, the lock never moves by itself: if the source
locked on falls silent and another goes on (the driver died behind a twin),
the input stays refused until `reset()` (the node's deactivate/activate).
"""

MAX_SKIP = 100    # messages one source may lose in a row and still be itself
MAX_OTHER_TRACKS = 8   # other sources followed at once (the oldest forgotten first)


class SourceLock:
    def __init__(self, topic, allow_several=False):
        self.topic = topic
        self.allow_several = allow_several
        self.count = None            # publishers in the last sample of the graph
        self.seen_several = False    # a second publisher was seen since the last reset
        self.last_sequence = None    # the locked source's
        self.other_tracks = []       # the last number of each other source seen
        self.refused = 0             # messages refused since the count was last above 1
        self.relocks = 0

    def reset(self):
        """Forget the source (the operator restarted the node's activity)."""
        self.seen_several = False
        self.last_sequence = None
        self.other_tracks = []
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
        if last is None:
            self.last_sequence = sequence
            return self.fault is None

        def step(previous):            # how closely `sequence` continues a track, or None
            return sequence - previous if previous < sequence <= previous + MAX_SKIP else None
        own = step(last)
        others = [(d, k) for k, t in enumerate(self.other_tracks) if (d := step(t)) is not None]
        closest_other = min(others, default=None)
        if own is not None and (closest_other is None or own < closest_other[0]):
            self.last_sequence = sequence
            return self.fault is None
        if not self.seen_several:       # the one source restarted
            self.last_sequence = sequence
            self.relocks += 1
            return self.fault is None
        if closest_other is not None:
            self.other_tracks[closest_other[1]] = sequence
        else:
            self.other_tracks = (self.other_tracks + [sequence])[-MAX_OTHER_TRACKS:]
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
