"""Build-a-Face's attempts in a therapist's session: each saved pose is one attempt of the
mode (its time to create and its curves created/modified/deleted are the report's effort
measures), recorded with the emotion it was built for (game.pose_emotion)."""

from __future__ import annotations


def running_session(app, mode: str | None):
    """The therapist's running session, when a scene of ``mode`` records attempts into one."""
    runner = app.state.get("therapist_session")
    if mode and runner is not None and not getattr(runner, "ended", False):
        return runner
    return None


def finish_pose_attempt(app, runner, character, joints, preset_tap) -> None:
    """End the saved pose's attempt: the target emotion if there was one, else the nearest
    preset by the scorer (marked as such); a preset tap saved as it is marked as a preset."""
    from game.camera.match import preset_poses
    from game.pose_emotion import pose_emotion

    target = getattr(runner.attempt, "emotion", None)
    pe = pose_emotion(character, joints, preset_poses(app), target=target, preset_tap=preset_tap)
    if pe.score is not None:
        runner.score(pe.score)
    runner.end_attempt(success=True, emotion=pe.emotion, target_pose=pe.target_pose)
