# @package model
head: axis_angle
