# @package model
head: quaternion
