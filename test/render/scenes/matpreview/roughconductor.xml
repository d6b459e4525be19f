<!-- matpreview's preview object: anisotropic GGX copper (alpha 0.05 by 0.3). -->
<bsdf type="roughconductor">
    <string name="material" value="Cu"/>
    <string name="distribution" value="ggx"/>
    <float name="alpha_u" value="0.05"/>
    <float name="alpha_v" value="0.3"/>
</bsdf>
