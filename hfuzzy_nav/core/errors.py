"""Errors the command line turns into one-line messages."""


class HfuzzyError(Exception):
    """Base of every error a user can cause with bad input."""


class ConfigError(HfuzzyError):
    """A configuration, rule or scenario file is malformed.

    The message names the file, the key and the reason, so a user knows
    exactly which line to fix.
    """

    def __init__(self, source, key, reason):
        self.source = str(source)
        self.key = key
        self.reason = reason
        where = f'{self.source}: ' if source else ''
        super().__init__(f'{where}{key}: {reason}')
