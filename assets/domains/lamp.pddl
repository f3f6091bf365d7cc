; The desk-lamp assembly of thesis §6.2.5, Table 6.1: the robot's pick and place actions.
; pick(?o, ?l): pre free, at(?o, ?l); add holding(?o); del at(?o, ?l), free.
; place(?o, ?l): pre holding(?o); add free, at(?o, ?l); del holding(?o).
(define (domain lamp)
  (:requirements :strips :typing)
  (:types part location)
  (:predicates
    (free)                        ; the robot's gripper is free
    (holding ?o - part)           ; the robot holds part ?o
    (at ?o - part ?l - location)) ; part ?o is at location ?l
  (:action pick
    :parameters (?o - part ?l - location)
    :precondition (and (free) (at ?o ?l))
    :effect (and (holding ?o) (not (at ?o ?l)) (not (free))))
  (:action place
    :parameters (?o - part ?l - location)
    :precondition (holding ?o)
    :effect (and (free) (at ?o ?l) (not (holding ?o)))))
