"""The one step controller: halve a step that fails, grow it back after easy ones.

Statics steps the load factor from 0 to 1 (:mod:`ancf2d.solvers.static`), dynamic relaxation
steps pseudo-time until the body is at rest (:mod:`ancf2d.solvers.relaxation`); both follow
the same policy:

* a step starts at the nominal length (and is cut to what is left of a finite interval);
* a failed step is halved and retried; below ``smallest`` the solver gives up;
* after two easy steps in a row (every accepted step, or those that took at most
  ``easy_iterations`` Newton iterations) a step shorter than the nominal one is doubled, up to
  the nominal length.
"""


class StepController:
    """The step length of a stepping solver.

    Parameters
    ----------
    nominal : float
        The initial and largest step (a load increment, or a pseudo-time step in s).
    smallest : float
        The solver gives up when a halved step falls below it.
    easy_iterations : int, optional
        An accepted step counts as easy when it took at most this many Newton iterations;
        without it, every accepted step is easy.

    ``step`` is the length of the next step, ``failed`` that of the last step that failed.
    """

    def __init__(self, nominal, smallest, easy_iterations=None):
        self.nominal = float(nominal)
        self.smallest = float(smallest)
        self.easy_iterations = easy_iterations
        self.step = self.nominal
        self.failed = None
        self._easy = 0

    def propose(self, remaining=None):
        """The next step, cut to ``remaining`` (what is left of the interval) if given; a cut
        step stays the current one."""
        if remaining is not None:
            self.step = min(self.step, remaining)
        return self.step

    def accept(self, iterations=None):
        """Note an accepted step (with its Newton ``iterations``): after two easy steps in a
        row, a short step is doubled (up to the nominal one)."""
        easy = self.easy_iterations is None or iterations <= self.easy_iterations
        self._easy = self._easy + 1 if easy else 0
        if self._easy >= 2 and self.step < self.nominal:
            self.step, self._easy = min(2.0 * self.step, self.nominal), 0

    def reject(self):
        """Note a failed step: halve it. Returns False when the halved step is below
        ``smallest`` (give up)."""
        self.failed = self.step
        self.step *= 0.5
        self._easy = 0
        return self.step >= self.smallest
