# @package model
head: euler
