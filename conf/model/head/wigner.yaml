# @package model
head: wigner
