# Parameters of the intent_keyboard node (key presses as emg/intent_command). Units in
# brackets; docs/parameters.md lists every parameter with its accepted range.
intent_keyboard:
  ros__parameters:
    release_time: 0.6                 # [s] a held key's class ends this long after its last repeat
    level: 0.5                        # [1] until a digit sets another
    repeat_period: 0.5                # [s] the intent sent again this often (0: on changes)
