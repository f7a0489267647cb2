"""Local path correction as a Python executor: Algorithm 1 (CorrectTransfer) and Algorithm 3
(the loop over the plan) written here, Algorithm 2 (CorrectHandoff) from the C++ library
(ctx.correct_handoff). It makes the same calls, in the same order, as the C++ `lpc` executor,
so on the same seeds it gives the same outcomes (python/tests/test_executor.py checks this on
the smoke experiment's LPC trials).

Run it with:  build/needlebench run examples/python/smoke_python.yaml --condition 1
(the YAML says executor: {type: python, module: lpc_executor.py, class: PythonLPC}).
"""

import needlebench as nb

COMPLETED = nb.Status.COMPLETED
FAILED = nb.Status.CORRECTION_FAILED


class PythonLPC:
    def __init__(self, params):
        # The executor section's values (module, class, the LPC tolerances) and the trial's
        # executor seed; this executor draws nothing at random.
        self.params = params

    def same_pose(self, a, b, p):
        position, rotation = nb.pose_error(a, b)
        return position < p["epsilon_position"] and rotation < p["epsilon_rotation"]

    # Algorithm 1: returns (Succeeded, status of the last motion).
    def correct_transfer(self, ctx, target, target_is_goal):
        p = ctx.params
        for _ in range(p["max_iterations"]):
            obs = ctx.observe(target.arm, target.grasp)
            if self.same_pose(obs.needle, target.needle, p):
                return True, COMPLETED
            position, rotation = nb.pose_error(obs.needle, target.needle)
            s = min(1.0, p["step_length"] / max(position, 1e-12),
                    p["step_rotation"] / max(rotation, 1e-12))
            step = nb.interpolate(obs.needle, target.needle, s)
            status = ctx.transfer(obs, step)
            if status == FAILED:  # the step cannot be planned: nothing moved
                ctx.log("CorrectTransfer (Python): step invalid (%s), %s" % (
                    ctx.detail, "Failure (target is the goal)" if target_is_goal else "Succeeded"))
                return not target_is_goal, COMPLETED
            ctx.count_correction()
            ctx.log("CorrectTransfer (Python): step %.2f mm / %.3f rad" % (
                1e3 * s * position, s * rotation))
            if status != COMPLETED:  # a slip or a drop stopped the step
                return False, status
        close = self.same_pose(ctx.observe(target.arm, target.grasp).needle, target.needle, p)
        ctx.log("CorrectTransfer (Python): iteration limit")
        return close or not target_is_goal, COMPLETED

    def fail(self, ctx, status, detail=None):
        if detail is not None:
            ctx.detail = detail
        return status

    # Algorithm 3.
    def run(self, plan, ctx):
        ok, why, segments = ctx.build_segments(plan)
        if not ok:
            return self.fail(ctx, FAILED, "original plan not executable: " + why)
        states, primitives = plan.states, plan.primitives
        n = len(segments)
        for k in range(n):
            ideal, target = states[k], states[k + 1]
            is_goal = k + 1 == n
            ctx.working_toward(k + 1, target)
            if segments[k].primitive == "transfer":
                ctx.log("segment %d: CorrectTransfer (Python)" % k)
                ctx.hold_with(target.arm)
                ok, _ = self.correct_transfer(ctx, target, is_goal)
                watched = ctx.watch_status()
                if watched != COMPLETED:
                    return watched
                if not ok:
                    return self.fail(ctx, FAILED, "CorrectTransfer failed toward the goal")
                held = ctx.check_held(target.arm)
                if held != COMPLETED:
                    return held
                continue
            ctx.log("segment %d: CorrectHandoff to PSM%d" % (k, target.arm + 1))
            branch, path = ctx.correct_handoff(ideal, target, segments[k])
            if path is None:
                return self.fail(ctx, FAILED, "CorrectHandoff failed: " + ctx.detail)
            last = "handoff" not in primitives[k + 1:]
            status = ctx.run_handoff(path, target.arm, last, is_goal)
            if status != COMPLETED:
                return status
            ctx.hold_with(target.arm)
            ok, _ = self.correct_transfer(ctx, target, is_goal)
            watched = ctx.watch_status()
            if watched != COMPLETED:
                return watched
            if not ok and is_goal:
                return self.fail(ctx, FAILED, "final CorrectTransfer failed")
            held = ctx.check_held(target.arm)
            if held != COMPLETED:
                return held
        return COMPLETED
