"""The smallest Python executor: the plan's own trajectories, whatever the needle does (the
open-loop baseline). It makes the same calls as the C++ `open_loop` executor, so on the same
seeds it ends trials as that one does (python/tests/test_executor.py).

In an experiment file: executor: {type: python, module: as_planned.py, class: AsPlanned}
"""

import needlebench as nb


class AsPlanned:
    def __init__(self, params):
        self.params = params  # the YAML section's values and "seed"; nothing random here

    def run(self, plan, ctx):
        ok, why, segments = ctx.build_segments(plan)
        if not ok:
            ctx.detail = "original plan not executable: " + why
            return nb.Status.CORRECTION_FAILED
        for k, segment in enumerate(segments):
            target = plan.states[k + 1]
            ctx.working_toward(k + 1, target)
            if segment.primitive == "transfer":
                ctx.log("segment %d: transfer as planned (Python)" % k)
                ctx.hold_with(target.arm)
                status = ctx.follow(segment.transfer.trajectory)
            else:
                ctx.log("segment %d: handoff to PSM%d as planned (Python)" % (k, target.arm + 1))
                # The executor's own belief: the runner perturbs every release but the plan's
                # final handoff, whatever this says.
                last_handoff = "handoff" not in plan.primitives[k + 1:]
                status = ctx.run_handoff(segment.handoff, target.arm, last_handoff,
                                         k + 1 == len(segments), check_observed_needle=False)
            if status == nb.Status.COMPLETED:
                status = ctx.check_held(target.arm)
            if status != nb.Status.COMPLETED:
                return status
        return nb.Status.COMPLETED
