; episodes of the class walk
(0
 (
  ("Motion(wubble,)" 1 5) ; trailing
  ("(x 3)" 0 2)
  ("Motion(wubble,)" 7 9)
 )
)
(ep1 ( ) ) ; an episode without fluents
