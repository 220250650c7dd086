# @package model
head: rot6d
