<!-- matpreview's preview object: invisible, leaving the diffuse interior. -->
<bsdf type="null"/>
