# A task's stage: what the user of a task does from now on (reach, descend, close, lift,
# carry, put_down, open, withdraw, settle; "done" after the last). Published by
# task_player on /task/stage at each change.

# stamp: time from which the stage holds.
std_msgs/Header header

# The task (pick_and_place).
string task

# The stage's name.
string stage
