<!-- matpreview's preview object: rough plastic (Beckmann, alpha 0.1). -->
<bsdf type="roughplastic">
    <string name="distribution" value="beckmann"/>
    <float name="alpha" value="0.1"/>
    <rgb name="diffuse_reflectance" value="0.1, 0.3, 0.7"/>
    <float name="int_ior" value="1.5"/>
</bsdf>
