"""Per task: our key numbers, the report's stated values, and a verdict.

The report's claims and stated numbers live in each scenario's `report:`
block; the family modules turn a task's runs into checks. A check is
"matches" when our number agrees with the report's statement within the
stated tolerance, otherwise "differs" with the reason, formatted from the
runs. Every tolerance is a named constant in the module of the task family
that uses it (tolerances.py for those several families share):

  free_motion   Tasks 2, 3    free fall: settled angles, TCP pose and velocity
  joint         Tasks 4-7     joint-space regulation: hold, PD, gravity offset, K_d tables
  cartesian     Tasks 8, 9    Cartesian impedance: reach, det J, response classes
  observer      Tasks 10-12   contact and the momentum observer
  nullspace     Task 16       nullspace damping and TCP interference
  singularity   Task 17       singularity avoidance
  response      (5, 7, 9)     step-response classes shared by joint and Cartesian tasks
  friction      (2, 3; all)   the plant friction the report never gives: Task 2's settling and
                              Task 3's peak at second 5 (checks added to those tasks), and the
                              reading of every task's checks across the b of sim/friction.py
"""

from .check import Check
from .friction import FRICTION_KINDS, reading
from .nullspace import SELF_MOTION_SPEED, TASK16_PAIRS, TASK16_TCP_BOUND, task16_tcp_gaps
from .observer import DETECTION_FRACTION, PENETRATION_BOUND_M
from .singularity import AVOIDANCE_M_BOUND, REPORT_AVOIDANCE_M_FRACTION
from .summary import TASKS, Context, TaskSummary, summarize

__all__ = [
    "AVOIDANCE_M_BOUND",
    "Check",
    "Context",
    "DETECTION_FRACTION",
    "FRICTION_KINDS",
    "PENETRATION_BOUND_M",
    "REPORT_AVOIDANCE_M_FRACTION",
    "SELF_MOTION_SPEED",
    "TASK16_PAIRS",
    "TASK16_TCP_BOUND",
    "TASKS",
    "TaskSummary",
    "reading",
    "summarize",
    "task16_tcp_gaps",
]
