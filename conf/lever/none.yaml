# @package _global_
# The recipe as it is (the baseline row of sweep=levers).
