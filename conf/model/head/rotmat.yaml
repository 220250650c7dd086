# @package model
head: rotmat
