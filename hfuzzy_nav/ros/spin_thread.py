"""An executor spun in a thread of its own, and stopped by joining that thread.

Not Executor.spin in a thread and Executor.shutdown(): Jazzy's shutdown does
not wait for the spin whatever its timeout (it skips its wait once it has set
the shutdown flag) and destroys the executor's guard condition while the other
thread may be building its wait set with it; that thread then dies with a
traceback (seen as 'Exception in thread ... (spin)' on a refused launch)."""
import threading

from rclpy.executors import ExternalShutdownException

POLL_S = 0.05       # the longest a stop waits for an idle executor to notice


class SpinThread:
    """Spins `executor` in a daemon thread until stop(). An exception the spin
    raises ends the thread and is kept in `error` (re-raised by check())."""

    def __init__(self, executor, name='spin'):
        self.executor = executor
        self.error = None
        self._stopping = threading.Event()
        self.thread = threading.Thread(target=self._spin, name=name, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            while not self._stopping.is_set() and self.executor.context.ok():
                self.executor.spin_once(timeout_sec=POLL_S)
        except ExternalShutdownException:
            pass
        except Exception as exc:  # noqa: BLE001 - kept for check(), not lost in a thread
            self.error = exc

    def check(self):
        """Raise what ended the spin, if anything did."""
        if self.error is not None:
            raise RuntimeError(f'the spin thread died: {type(self.error).__name__}: '
                               f'{self.error}') from self.error

    def stop(self, timeout_s=10.0):
        """End the spin, wait for the callback in progress, then shut the
        executor down. False (the executor left alone) if a callback is still
        running after timeout_s."""
        self._stopping.set()
        self.executor.wake()
        self.thread.join(timeout_s)
        if self.thread.is_alive():
            return False
        self.executor.shutdown()
        return True
