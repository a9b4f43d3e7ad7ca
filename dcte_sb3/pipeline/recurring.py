"""Conflicts that come back: a pair replanned again within a few rounds joins the robots it
went round with into one group.

On dense maps a round's pairs can undo each other round after round. On dense20's instance 0
at 64 robots (benchmarks/notes/2026-12-25-resolver-r2-and-dense-parts.md), from round 22 on:
the pair (15, 28) is planned with robot 51 released from the confirmed paths, the next round's
pair (15, 51) is planned with 28 left out and gives it its conflict back, and so on up to
``max_rounds``. No pair of the three can end it: they need one joint plan. So when a round's
pair was a group ``returns`` times in the last ``within_rounds`` rounds, the robots that shared
a group with either of its robots since the first of those join it, up to ``max_robots`` (5**3
joint actions for three), where no other group of the round has them.

A pair that comes back once is common on dense maps and most such pairs the resolver plans
again in milliseconds, where a group of three trains for 5 to 23 s: on a dense tuning map that
grew on a first return, eight groups of three trained and the run reached its time limit in
round 16, where without the part it was solved in round 17 in 42 s (the notes of 2026-12-25).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

Group = tuple[int, ...]


@dataclass
class RecurringGroups:
    """The groups of the rounds so far, and the rule that grows a group that comes back.

    :param max_robots: most robots a grown group holds (the stage-3 function must take groups
        of this size: ``replan_jointly`` trains a joint DQN of ``5**max_robots`` actions where
        its pairwise resolver does not apply).
    :param within_rounds: how many rounds back a group counts as the same conflict come back.
    :param returns: how many of those rounds the pair must have been a group in (1: once before).
    """

    max_robots: int = 3
    within_rounds: int = 4
    returns: int = 2
    rounds: list[tuple[Group, ...]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.max_robots < 3:
            raise ValueError(f"recurring groups: max_robots must be at least 3 to grow a pair, got {self.max_robots}")
        if not 1 <= self.returns <= self.within_rounds:
            raise ValueError(
                f"recurring groups: returns must be from 1 to within_rounds={self.within_rounds}, got {self.returns}"
            )

    def regroup(self, groups: Sequence[Group]) -> tuple[list[Group], list[dict[str, list[int]]]]:
        """This round's groups, those that came back grown, and what grew (robots 1-based: the
        group as split, the robots added); the round is remembered as regrouped."""
        regrouped: list[Group] = []
        taken = {robot for group in groups for robot in group}
        record: list[dict[str, list[int]]] = []
        for group in groups:
            companions = self._companions(group)
            added = [robot for robot in sorted(companions) if robot not in taken][: self.max_robots - len(group)]
            if added:
                taken.update(added)
                record.append({"group": [r + 1 for r in group], "added": [r + 1 for r in added]})
            regrouped.append(tuple(sorted((*group, *added))))
        self.rounds.append(tuple(regrouped))
        return regrouped, record

    def _companions(self, group: Group) -> set[int]:
        """The robots that shared a group with one of ``group``'s since the first of the last
        ``returns`` rounds it was a group in (within ``within_rounds``); none where it was a group
        in fewer of them."""
        recent = self.rounds[-self.within_rounds :]
        members = set(group)
        seen = [i for i, round_groups in enumerate(recent) if members <= set(_group_with(round_groups, group))]
        if len(seen) < self.returns:
            return set()
        companions: set[int] = set()
        for round_groups in recent[seen[-self.returns] :]:
            for other in round_groups:
                if members & set(other):
                    companions |= set(other) - members
        return companions


def _group_with(round_groups: Sequence[Group], group: Group) -> Group:
    """The group of ``round_groups`` holding ``group``'s first robot (empty where none does)."""
    return next((other for other in round_groups if group[0] in other), ())
