"""Who is talking on an input: one publisher, and the same one.

A second publisher on an input a node acts on (a stale driver's twin
republishing the last encoder angles, a forgotten `ros2 topic pub`) is a
fault, seen two ways:

- the graph's publisher count, sampled by the node (`publishers`);
- the publication sequence numbers of what arrives (`arrived`): one
  publisher's go up by one per message (a lost message skips some), so a
  message that does not continue the sequence by at most MAX_SKIP comes
  from another source. The node locks onto one source and refuses the rest.
  Each other source's numbers are followed too (a track each): a message
  goes to the track it continues most closely, and on a tie to another
  source's, so a flood whose numbers run past the locked source's does not
  take the lock, and once it is gone the source locked on is acted on
  again. (Without the publisher's identity, which rclpy does not give, a
  source that overtakes a slower one's numbers swaps tracks with it: the
  input then stays refused until reset(), still safe.)

Without a second publisher seen, a broken sequence is a restarted source
(its numbers start again): the lock moves to it, with a note; if the old
numbers then go on, it was a second source after all (one not yet in the
sampled count): the lock goes back and the second publisher counts as seen.
Once a second publisher was seen, the lock never moves by itself: while
the source locked on is silent and another goes on (the driver died behind
a twin), the input stays refused, until `reset()` (the node's
deactivate/activate) or the source locked on speaks again.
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
        self.previous_lock = None    # the track locked before the last relock
        self.refused = 0             # messages of others since the source locked on last spoke
        self.relocks = 0

    def reset(self):
        """Forget the source (the operator restarted the node's activity)."""
        self.seen_several = False
        self.last_sequence = None
        self.other_tracks = []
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
        if self.last_sequence is None:
            self.last_sequence = sequence
            return self.fault is None

        def step(previous):            # how closely `sequence` continues a track, or None
            return sequence - previous if previous < sequence <= previous + MAX_SKIP else None
        own = step(self.last_sequence)
        others = [(d, k) for k, t in enumerate(self.other_tracks) if (d := step(t)) is not None]
        closest = min(others, default=None)
        if own is not None and (closest is None or own < closest[0]):
            return self._locked_source_spoke(sequence)
        if closest is not None and not self.seen_several \
                and self.other_tracks[closest[1]] == self.previous_lock:
            # the numbers locked on before the relock go on: two sources, not a restart
            self.seen_several = True
            del self.other_tracks[closest[1]]
            self.other_tracks.append(self.last_sequence)
            self.previous_lock = None
            return self._locked_source_spoke(sequence)
        if closest is None and not self.seen_several:       # the one source restarted
            self.other_tracks = (self.other_tracks + [self.last_sequence])[-MAX_OTHER_TRACKS:]
            self.previous_lock = self.last_sequence
            self.last_sequence = sequence
            self.relocks += 1
            return self.fault is None
        if closest is not None:
            if self.other_tracks[closest[1]] == self.previous_lock:
                self.previous_lock = sequence
            self.other_tracks[closest[1]] = sequence
        else:
            self.other_tracks = (self.other_tracks + [sequence])[-MAX_OTHER_TRACKS:]
        self.refused += 1
        return False

    def _locked_source_spoke(self, sequence):
        self.last_sequence = sequence
        self.refused = 0
        return self.fault is None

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
