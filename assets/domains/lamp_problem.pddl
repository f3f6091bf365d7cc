; The four lamp-body parts P1–P4 start at locations l1–l4 (thesis §6.2.5, Fig 6.2) with the
; gripper free; they are to be brought to the assembly fixture, where they are screwed together.
(define (problem lamp-assembly)
  (:domain lamp)
  (:objects
    p1 p2 p3 p4 - part
    l1 l2 l3 l4 fixture - location)
  (:init
    (free)
    (at p1 l1)
    (at p2 l2)
    (at p3 l3)
    (at p4 l4))
  (:goal (and (at p1 fixture) (at p2 fixture) (at p3 fixture) (at p4 fixture) (free))))
