# Parameters of the task_player node (a person doing a task on the node graph). Units in
# brackets; docs/parameters.md lists every parameter with its accepted range.
task_player:
  ros__parameters:
    suite_file: eval_tasks.yaml       # relative: the package's config/
    trial: 0                          # [1] the suite's trial, as hand-eval counts them
    pose_rate: 200.0                  # [Hz] arm poses per simulated second
    wait_for_subscribers: 1           # [1] on arm/base_pose and emg/intent_command each
    exit_when_done: true
